//! The paper's Figure 4 as benchmark scenarios: frames per second and quality of each method
//! as the force on the pole grows (4a) and as the mesh grows (4b).

use crate::sim::{FrameInput, Method, Params, PoleDrive, Simulation};
use glam::Vec3;
use serde::Serialize;
use std::time::Instant;

/// The paper's forces are unitless; drape's benchmark force unit is this many newtons.
pub const FORCE_UNIT_N: f32 = 1.0e-3;
/// Frames the flag hangs still before the force starts.
pub const WARMUP_FRAMES: usize = 30;
/// Frames after which the push on the pole reverses (a wave of 2·15 frames = 1 s at 30 fps).
pub const HALF_PERIOD_FRAMES: usize = 15;

/// Which figure to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Figure {
    /// 50 × 50 cloth, force 10 ..= 24 in steps of 2.
    Fig4a,
    /// Force 20, mesh 20² … 80², 128², 256².
    Fig4b,
}

impl Figure {
    /// The (force, nx = ny) pairs the figure sweeps.
    pub fn points(self) -> Vec<(f32, usize)> {
        match self {
            Figure::Fig4a => (10..=24).step_by(2).map(|f| (f as f32, 50)).collect(),
            Figure::Fig4b => [20, 30, 40, 50, 60, 70, 80, 128, 256]
                .into_iter()
                .map(|n| (20.0, n))
                .collect(),
        }
    }
}

/// The scene every row uses, stated next to every number.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    /// Which figure.
    pub figure: Figure,
    /// Cloth width and height, m.
    pub cloth_size_m: [f32; 2],
    /// Total cloth mass, kg.
    pub mass_kg: f32,
    /// Frame time h, s.
    pub time_step_s: f32,
    /// What the force is and how it is applied.
    pub force: String,
    /// Frames hanging still, then frames measured.
    pub warmup_frames: usize,
    /// Frames measured per row.
    pub frames: usize,
    /// Base parameters (the method switches are set per row).
    pub params: Params,
}

/// One method at one force and mesh size.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Method preset.
    pub method: String,
    /// Force in benchmark units.
    pub force: f32,
    /// Grid points along the width.
    pub nx: usize,
    /// Grid points along the height.
    pub ny: usize,
    /// Solver frames per second (the step alone, metrics excluded).
    pub frames_per_sec: f64,
    /// Mean constraint iterations per frame.
    pub iterations_mean: f64,
    /// Most constraint iterations in one frame.
    pub iterations_max: u32,
    /// Largest structural strain seen over the measured frames.
    pub max_strain: f32,
    /// Mean fraction of super-elastic structural springs over the measured frames.
    pub superelastic_fraction: f32,
    /// Mean zigzag score (radians) over the measured frames.
    pub zigzag: f32,
}

/// A whole figure's results.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The scene.
    pub scenario: Scenario,
    /// One row per method and sweep point.
    pub rows: Vec<Row>,
}

/// The base parameters of the benchmark: drape's default flag without wind. Tethers are off
/// unless asked for, so that the methods are exactly the paper's.
pub fn base_params(tethers: bool) -> Params {
    Params {
        tethers,
        wind_speed: 0.0,
        ..Params::default()
    }
}

/// The scenario of `figure` with `frames` measured frames per row.
pub fn scenario(figure: Figure, frames: usize, tethers: bool) -> Scenario {
    let p = base_params(tethers);
    Scenario {
        figure,
        cloth_size_m: [p.width, p.height()],
        mass_kg: p.mass,
        time_step_s: p.time_step,
        force: format!(
            "F x {FORCE_UNIT_N} N on the pole's points S, along +z (normal to the flag), \
             reversing every {HALF_PERIOD_FRAMES} frames; S = top and bottom of the hoist edge"
        ),
        warmup_frames: WARMUP_FRAMES,
        frames,
        params: p,
    }
}

/// The pole input on measured frame `frame` (counted from the end of the warm-up).
pub fn force_input(force: f32, frame: usize) -> FrameInput {
    let sign = if (frame / HALF_PERIOD_FRAMES) % 2 == 0 {
        1.0
    } else {
        -1.0
    };
    FrameInput {
        pole: PoleDrive::Force(Vec3::Z * (sign * force * FORCE_UNIT_N)),
        grab: None,
    }
}

/// A simulation of `method` at mesh `n × n`, warmed up and ready for the force.
pub fn prepared(method: Method, n: usize, tethers: bool) -> Simulation {
    let mut p = base_params(tethers);
    p.nx = n;
    p.ny = n;
    p.apply_method(method);
    let mut sim = Simulation::new(p).expect("benchmark parameters are valid");
    for _ in 0..WARMUP_FRAMES {
        sim.step(&FrameInput::default());
    }
    sim
}

/// Run one row: `frames` frames of `method` under `force` on an `n × n` cloth.
pub fn run_row(method: Method, force: f32, n: usize, frames: usize, tethers: bool) -> Row {
    let mut sim = prepared(method, n, tethers);
    let mut solver_time = 0.0f64;
    let (mut iterations, mut iterations_max) = (0u64, 0u32);
    let (mut max_strain, mut superelastic, mut zigzag) = (f32::NEG_INFINITY, 0.0f64, 0.0f64);
    for frame in 0..frames {
        let input = force_input(force, frame);
        let t = Instant::now();
        let report = sim.step(&input);
        solver_time += t.elapsed().as_secs_f64();
        iterations += u64::from(report.constraint_iterations);
        iterations_max = iterations_max.max(report.constraint_iterations);
        let m = sim.metrics();
        max_strain = max_strain.max(m.max_strain);
        superelastic += f64::from(m.superelastic_fraction);
        zigzag += f64::from(m.zigzag);
    }
    let frames_f = frames.max(1) as f64;
    Row {
        method: method.name().to_string(),
        force,
        nx: n,
        ny: n,
        frames_per_sec: frames_f / solver_time.max(1e-12),
        iterations_mean: iterations as f64 / frames_f,
        iterations_max,
        max_strain,
        superelastic_fraction: (superelastic / frames_f) as f32,
        zigzag: (zigzag / frames_f) as f32,
    }
}

/// Run a whole figure for the paper's two methods (and the explicit baseline in 4a).
pub fn run(figure: Figure, frames: usize, tethers: bool, mut progress: impl FnMut(&Row)) -> Report {
    let methods: &[Method] = match figure {
        Figure::Fig4a => &[Method::Paper, Method::Provot, Method::Explicit],
        Figure::Fig4b => &[Method::Paper, Method::Provot],
    };
    let mut rows = Vec::new();
    for (force, n) in figure.points() {
        for &method in methods {
            // Large meshes are slow under `provot`; fewer frames keep the sweep short.
            let frames = if n >= 128 {
                frames.div_ceil(4).max(1)
            } else {
                frames
            };
            let row = run_row(method, force, n, frames, tethers);
            progress(&row);
            rows.push(row);
        }
    }
    Report {
        scenario: scenario(figure, frames, tethers),
        rows,
    }
}

/// The report as an aligned text table.
pub fn table(report: &Report) -> String {
    let mut out = format!(
        "{:<9} {:>6} {:>9} {:>11} {:>9} {:>8} {:>10} {:>8} {:>7}\n",
        "method",
        "force",
        "mesh",
        "frames/s",
        "iter_mean",
        "iter_max",
        "max_strain",
        "superel",
        "zigzag"
    );
    for r in &report.rows {
        out += &format!(
            "{:<9} {:>6} {:>9} {:>11.1} {:>9.1} {:>8} {:>10.3} {:>7.1}% {:>7.3}\n",
            r.method,
            r.force,
            format!("{}x{}", r.nx, r.ny),
            r.frames_per_sec,
            r.iterations_mean,
            r.iterations_max,
            r.max_strain,
            r.superelastic_fraction * 100.0,
            r.zigzag
        );
    }
    out
}
