//! `drape bench contact`: the contact scenes (the shipped scenarios and a flag left in still
//! air) played with the defaults, each frame timed and judged by the exact intersection
//! counts, which share no code with the contact step.

use crate::model::scenario::{Action, Player, Scenario, ScenarioError};
use crate::sim::{Params, Simulation};
use serde::Serialize;
use std::time::Instant;

/// The scenes, in report order: the bundled scenarios by name, and `still`.
pub const CONTACT_SCENES: [&str; 7] = ["hang", "wave", "yank", "fold", "wrap", "drop", "still"];

/// A flag left to hang in still air for 8 s: it settles against the pole.
const STILL_AIR: &str = r#"Scenario(frames: 240, set: [("wind_speed", "0")])"#;

/// The scene `name` of [`CONTACT_SCENES`] as a scenario.
pub fn contact_scene(name: &str) -> Option<Scenario> {
    let text = match name {
        "hang" => include_str!("../../assets/scenarios/hang.ron"),
        "wave" => include_str!("../../assets/scenarios/wave.ron"),
        "yank" => include_str!("../../assets/scenarios/yank.ron"),
        "fold" => include_str!("../../assets/scenarios/fold.ron"),
        "wrap" => include_str!("../../assets/scenarios/wrap.ron"),
        "drop" => include_str!("../../assets/scenarios/drop.ron"),
        "still" => STILL_AIR,
        _ => return None,
    };
    Some(Scenario::parse(text, name).expect("the bundled contact scenes parse"))
}

/// The scenes are written for the default 50 x 50 flag: on an `nx` x `ny` one, a grab
/// takes the point at the same place on the flag.
fn fit_grabs(scenario: &mut Scenario, (nx, ny): (usize, usize)) {
    let at = |k: u32, n: usize| ((k as f32 / 49.0) * (n - 1) as f32).round() as u32;
    for e in &mut scenario.events {
        if let Action::Grab { point, .. } = &mut e.action {
            *point = (at(point.0, nx), at(point.1, ny));
        }
    }
}

/// One scene's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactRow {
    /// The scene's name.
    pub scene: String,
    /// Frames played.
    pub frames: u32,
    /// Mean solver wall-clock time per frame, ms.
    pub ms_mean: f64,
    /// 95th percentile of the solver time per frame, ms.
    pub ms_p95: f64,
    /// Mean time of the contact stages per frame, ms: self-collision with untangling, and
    /// the ground's and the pole's contacts with the velocity update (stage timing on).
    pub contact_ms_mean: f64,
    /// Frames that ended with the cloth through itself or through the pole.
    pub frames_with_crossings: u32,
    /// Most edge–triangle pairs through each other in one frame.
    pub max_self_intersections: u32,
    /// Most cloth edges through the pole in one frame.
    pub max_pole_crossings: u32,
    /// Largest structural strain over all frames.
    pub max_strain: f32,
    /// Mean share of structural springs past τc over all frames.
    pub superelastic_fraction: f32,
}

/// The benchmark's rows, and what they ran on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactReport {
    /// Grid points per side.
    pub n: usize,
    /// Solver threads.
    pub threads: usize,
    /// One row per scene.
    pub rows: Vec<ContactRow>,
}

/// Play one scene on top of `base` and measure it.
pub fn run_contact_scene(base: &Params, name: &str) -> Result<ContactRow, ScenarioError> {
    let mut scenario = contact_scene(name).expect("a scene of CONTACT_SCENES");
    fit_grabs(&mut scenario, (base.nx, base.ny));
    let bad = |source| ScenarioError::Param {
        path: name.to_string(),
        source,
    };
    let mut params = base.clone();
    scenario.apply_initial(&mut params).map_err(bad)?;
    let frames = scenario.frames;
    let mut sim = Simulation::new(params).map_err(bad)?;
    sim.set_stage_timing(true);
    let mut player = Player::new(scenario);
    let mut ms = Vec::with_capacity(frames as usize);
    let (mut contact, mut tau) = (0.0f64, 0.0f64);
    let mut row = ContactRow {
        scene: name.to_string(),
        frames,
        ms_mean: 0.0,
        ms_p95: 0.0,
        contact_ms_mean: 0.0,
        frames_with_crossings: 0,
        max_self_intersections: 0,
        max_pole_crossings: 0,
        max_strain: 0.0,
        superelastic_fraction: 0.0,
    };
    for _ in 0..frames {
        let t = Instant::now();
        let report = player.step(&mut sim)?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        contact += (report.times.self_collision + report.times.contacts) * 1e3;
        let m = sim.metrics();
        row.frames_with_crossings += u32::from(m.self_intersections + m.pole_crossings > 0);
        row.max_self_intersections = row.max_self_intersections.max(m.self_intersections);
        row.max_pole_crossings = row.max_pole_crossings.max(m.pole_crossings);
        row.max_strain = row.max_strain.max(m.max_strain);
        tau += f64::from(m.superelastic_fraction);
    }
    let count = f64::from(frames.max(1));
    row.ms_mean = ms.iter().sum::<f64>() / count;
    ms.sort_by(f64::total_cmp);
    row.ms_p95 = ms[((ms.len() as f64 * 0.95) as usize).min(ms.len() - 1)];
    row.contact_ms_mean = contact / count;
    row.superelastic_fraction = (tau / count) as f32;
    Ok(row)
}

/// Every scene of [`CONTACT_SCENES`] on top of `base`, after a warm-up; `progress` hears of
/// each row as it is done.
pub fn run_contact(
    base: &Params,
    mut progress: impl FnMut(&ContactRow),
) -> Result<ContactReport, ScenarioError> {
    let mut warm = Simulation::new(base.clone()).map_err(|source| ScenarioError::Param {
        path: "the base parameters".into(),
        source,
    })?;
    for _ in 0..30 {
        warm.step(&Default::default());
    }
    let mut rows = Vec::new();
    for name in CONTACT_SCENES {
        let row = run_contact_scene(base, name)?;
        progress(&row);
        rows.push(row);
    }
    Ok(ContactReport {
        n: base.nx,
        threads: warm.threads(),
        rows,
    })
}

/// The report as a Markdown table.
pub fn contact_table(report: &ContactReport) -> String {
    let mut out = String::from(
        "| scene | frames | ms mean | ms p95 | contact ms | frames crossing | most through itself | most through pole | max strain | over τc |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &report.rows {
        out.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} | {:.3} | {} | {} | {} | {:.3} | {:.1} % |\n",
            r.scene,
            r.frames,
            r.ms_mean,
            r.ms_p95,
            r.contact_ms_mean,
            r.frames_with_crossings,
            r.max_self_intersections,
            r.max_pole_crossings,
            r.max_strain,
            100.0 * r.superelastic_fraction
        ));
    }
    out
}
