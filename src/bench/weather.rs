//! `drape bench weather`: the flag hanging in winds from still air to a 20 m/s gale, and the
//! wave, per method: strain, time, effort, and how the flag streams (the angle between the
//! wind and its mean plane, the fly edge's flutter amplitude and frequency).

use crate::model::scenario::{Player, Scenario, ScenarioError};
use crate::sim::{Method, Params, Simulation};
use glam::Vec3;
use serde::Serialize;
use std::time::Instant;

/// The winds of the hanging rows, m/s.
pub const WINDS: [f32; 7] = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 20.0];

/// The methods compared.
pub const WEATHER_METHODS: [Method; 3] = [Method::Drape, Method::Xpbd, Method::Paper];

/// Frames of a hanging row, and the first that counts (1-based).
const HANG_FRAMES: (u32, u32) = (150, 90);

/// Gusts and heading of the hanging rows (the heading off the pole, so the wind also
/// presses the flag against it).
const GUSTS: &str = "0.3";
const HEADING: &str = "-20";

/// One run's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeatherRow {
    /// `hang` or `wave`.
    pub scene: String,
    /// Mean wind speed, m/s.
    pub wind: f32,
    /// The method's preset name.
    pub method: String,
    /// Mean share of structural springs past τc over the counted frames.
    pub superelastic_fraction: f32,
    /// Largest structural strain over the counted frames.
    pub max_strain: f32,
    /// Mean and 95th percentile of the solver time per frame, ms.
    pub ms_mean: f64,
    /// See `ms_mean`.
    pub ms_p95: f64,
    /// Sub-steps a frame, mean.
    pub substeps_mean: f64,
    /// Constraint passes a sub-step, mean.
    pub passes_mean: f64,
    /// Constraint passes a frame (over all its sub-steps), mean.
    pub passes_per_frame: f64,
    /// Mean angle between the wind and the flag's mean plane, degrees (0: the flag lies
    /// along the wind; 90: it faces it like a sail).
    pub plane_angle_deg: f32,
    /// Half the range of the fly edge's middle point across the wind, m.
    pub flutter_amplitude_m: f32,
    /// How often the fly edge's middle point swings across the wind, Hz.
    pub flutter_hz: f32,
}

/// The benchmark's rows and what they ran on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeatherReport {
    /// Grid points per side.
    pub n: usize,
    /// Solver threads.
    pub threads: usize,
    /// Every row: each wind, then the wave, for each method.
    pub rows: Vec<WeatherRow>,
}

/// The unit vector the wind blows along at heading `degrees` (0 along +x).
fn wind_direction(degrees: f32) -> Vec3 {
    let a = degrees.to_radians();
    Vec3::new(a.cos(), 0.0, -a.sin())
}

/// The flag's mean plane normal: its triangles' area-weighted normals summed.
fn mean_normal(sim: &Simulation) -> Vec3 {
    let x = sim.positions();
    sim.grid()
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| x[i as usize]);
            (b - a).cross(c - a)
        })
        .sum::<Vec3>()
        .normalize_or_zero()
}

/// Play one row: `base` with `method`'s stages, in `scenario`, counting from `from`.
pub(super) fn run_row(
    base: &Params,
    method: Method,
    scene: &str,
    scenario: Scenario,
    from: u32,
) -> Result<WeatherRow, ScenarioError> {
    let bad = |source| ScenarioError::Param {
        path: scene.to_string(),
        source,
    };
    let mut params = base.clone();
    params.apply_method(method);
    scenario.apply_initial(&mut params).map_err(bad)?;
    let frames = scenario.frames;
    let mut sim = Simulation::new(params).map_err(bad)?;
    let mut player = Player::new(scenario);
    let (mut ms, mut across) = (Vec::new(), Vec::new());
    let (mut tau, mut strain, mut angle) = (0.0f64, 0.0f32, 0.0f64);
    let (mut substeps, mut passes, mut frame_passes) = (0.0f64, 0.0f64, 0.0f64);
    let mut wind = 0.0;
    for frame in 1..=frames {
        let t = Instant::now();
        let report = player.step(&mut sim)?;
        let elapsed = t.elapsed().as_secs_f64() * 1e3;
        if frame < from {
            continue;
        }
        ms.push(elapsed);
        let p = sim.params();
        wind = p.wind_speed;
        let m = sim.strain_metrics();
        tau += f64::from(m.superelastic_fraction);
        strain = strain.max(m.max_strain);
        // A frame taken again did the sub-steps of both tries.
        let steps = (report.substeps + report.retaken_substeps).max(1);
        substeps += f64::from(steps);
        passes += f64::from(report.constraint_iterations) / f64::from(steps);
        frame_passes += f64::from(report.constraint_iterations);
        let w = wind_direction(p.wind_direction);
        angle += f64::from(
            w.dot(mean_normal(&sim))
                .abs()
                .clamp(0.0, 1.0)
                .asin()
                .to_degrees(),
        );
        let g = sim.grid();
        let fly = sim.positions()[g.index(g.nx - 1, g.ny / 2)];
        across.push(fly.dot(Vec3::Y.cross(w)));
    }
    let count = ms.len().max(1) as f64;
    let (flutter_amplitude_m, flutter_hz) =
        flutter(&across, count * f64::from(sim.params().time_step));
    let ms_mean = ms.iter().sum::<f64>() / count;
    ms.sort_by(f64::total_cmp);
    Ok(WeatherRow {
        scene: scene.to_string(),
        wind,
        method: method.name().to_string(),
        superelastic_fraction: (tau / count) as f32,
        max_strain: strain,
        ms_mean,
        ms_p95: ms[((ms.len() as f64 * 0.95) as usize).min(ms.len() - 1)],
        substeps_mean: substeps / count,
        passes_mean: passes / count,
        passes_per_frame: frame_passes / count,
        plane_angle_deg: (angle / count) as f32,
        flutter_amplitude_m,
        flutter_hz,
    })
}

/// The fly edge's flutter from its offsets `across` the wind over `seconds`: half its
/// swing, m, and how often it crosses its mean and back, Hz.
fn flutter(across: &[f32], seconds: f64) -> (f32, f32) {
    if across.is_empty() {
        return (0.0, 0.0);
    }
    let middle = across.iter().sum::<f32>() / across.len() as f32;
    let (lo, hi) = across
        .iter()
        .fold((f32::MAX, f32::MIN), |(l, h), &a| (l.min(a), h.max(a)));
    let swings = across
        .windows(2)
        .filter(|w| (w[0] - middle) * (w[1] - middle) < 0.0)
        .count();
    (0.5 * (hi - lo), (swings as f64 / 2.0 / seconds) as f32)
}

/// Every row on top of `base` (its mesh and threads; each method sets its own stages),
/// after a warm-up; `progress` hears of each row as it is done.
pub fn run_weather(
    base: &Params,
    mut progress: impl FnMut(&WeatherRow),
) -> Result<WeatherReport, ScenarioError> {
    // The first row would run cold.
    let mut warm = Simulation::new(base.clone()).map_err(|source| ScenarioError::Param {
        path: "the base parameters".into(),
        source,
    })?;
    for _ in 0..30 {
        warm.step(&Default::default());
    }
    let threads = warm.threads();
    let mut rows = Vec::new();
    for method in WEATHER_METHODS {
        for wind in WINDS {
            let scenario = Scenario {
                frames: HANG_FRAMES.0,
                set: vec![
                    ("wind_speed".into(), wind.to_string()),
                    ("wind_gust".into(), GUSTS.into()),
                    ("wind_direction".into(), HEADING.into()),
                ],
                ..Scenario::default()
            };
            let row = run_row(base, method, "hang", scenario, HANG_FRAMES.1)?;
            progress(&row);
            rows.push(row);
        }
        let wave = Scenario::parse(include_str!("../../assets/scenarios/wave.ron"), "wave.ron")
            .expect("the bundled wave parses");
        let row = run_row(base, method, "wave", wave, 1)?;
        progress(&row);
        rows.push(row);
    }
    Ok(WeatherReport {
        n: base.nx,
        threads,
        rows,
    })
}

/// The report as a Markdown table.
pub fn weather_table(report: &WeatherReport) -> String {
    let mut out = String::from(
        "| scene | wind (m/s) | method | over τc | max strain | ms mean | ms p95 | sub-steps | passes | plane angle (°) | flutter (m) | flutter (Hz) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &report.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {:.1} % | {:.3} | {:.2} | {:.2} | {:.0} | {:.2} | {:.0} | {:.3} | {:.2} |\n",
            r.scene,
            r.wind,
            r.method,
            100.0 * r.superelastic_fraction,
            r.max_strain,
            r.ms_mean,
            r.ms_p95,
            r.substeps_mean,
            r.passes_mean,
            r.plane_angle_deg,
            r.flutter_amplitude_m,
            r.flutter_hz
        ));
    }
    out
}
