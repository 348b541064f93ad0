//! Every measurement in one home: the paper's Figure 4 as benchmark scenarios (frames per
//! second and quality of each method as the force on the pole grows, 4a, and as the mesh
//! grows, 4b), here; the mesh scale and the renderer's time, re-exported; `quality`,
//! `weather` and `contact`, each with its report; and `plot`, which draws them.

use crate::model::{FrameOptions, SceneView};
use crate::render::headless::{default_flag, Headless};
use crate::render::RenderError;
use crate::sim::{FrameInput, Method, Params, PoleDrive, Simulation, StageTimes};
use glam::Vec3;
use serde::Serialize;
use std::time::Instant;

pub mod contact;
pub mod plot;
pub mod quality;
mod render;
mod scale;
pub mod weather;
pub use render::*;
pub use scale::*;

/// The paper's forces are unitless; drape's benchmark force unit is this many newtons.
pub const FORCE_UNIT_N: f32 = 1.0e-3;
/// Frames the flag hangs still before the force starts.
pub const WARMUP_FRAMES: usize = 30;
/// Frames after which the push on the pole reverses (a wave of 2·15 frames = 1 s at 30 fps).
pub const HALF_PERIOD_FRAMES: usize = 15;
/// Timed repeats of every row; the row reports their median.
pub const REPEATS: usize = 3;

/// Frames the flag hangs before the force in the settled scene (its 30 sub-steps a frame
/// need longer to come to rest than the paper's one step).
pub const SETTLED_WARMUP_FRAMES: usize = 150;

/// Spring stiffness of the settled scene, N/m: the smallest of those measured (1, 40, 100,
/// 400) at which the paper's method hangs at rest with no spring over τc and no pass
/// iteration. drape's own k = 1 leans on the pass to carry the weight, which would keep the
/// pass busy at rest.
pub const SETTLED_K: f32 = 400.0;

/// Sub-steps per frame of the settled scene (mesh-scaled): the `drape` preset's when the
/// scene was defined, kept so its Figure 4 stays comparable as the preset moves on.
pub const SETTLED_SUBSTEPS: u32 = 30;

/// The scene a Figure 4 row runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BenchScene {
    /// The paper's frame: one step per frame with its spring constant; at rest the flag
    /// already hangs past τc, so `provot` hits its cap even before the force.
    #[default]
    PaperFrame,
    /// Small steps ([`SETTLED_SUBSTEPS`]), and springs stiff enough ([`SETTLED_K`]) to carry the
    /// flag's weight, with each method's stages as the paper defines them: at rest the cloth
    /// satisfies τc, and the force alone makes the pass work.
    Settled,
}

impl BenchScene {
    /// The name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            BenchScene::PaperFrame => "paper_frame",
            BenchScene::Settled => "settled",
        }
    }
}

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
    /// The scene (`paper_frame` unless `--scene settled`).
    pub scene: BenchScene,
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
    /// The scene.
    pub scene: BenchScene,
    /// Force in benchmark units.
    pub force: f32,
    /// Grid points along the width.
    pub nx: usize,
    /// Grid points along the height.
    pub ny: usize,
    /// Solver threads.
    pub threads: usize,
    /// Solver frames per second (the step alone, metrics excluded; median of the repeats).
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
        scene: BenchScene::PaperFrame,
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

/// A simulation of `method` at mesh `n × n` on `threads` threads (0 = automatic), warmed up
/// and ready for the force.
pub fn prepared(method: Method, n: usize, tethers: bool, threads: u32) -> Simulation {
    prepared_in(BenchScene::PaperFrame, method, n, tethers, threads)
}

/// The parameters of `method` in `scene` at mesh `n × n`.
pub fn scene_params(
    scene: BenchScene,
    method: Method,
    n: usize,
    tethers: bool,
    threads: u32,
) -> Params {
    let mut p = base_params(tethers);
    p.nx = n;
    p.ny = n;
    p.threads = threads;
    p.apply_method(method);
    if scene == BenchScene::Settled {
        p.substeps = SETTLED_SUBSTEPS;
        p.k = SETTLED_K;
        p.mesh_scaling = true;
    }
    p
}

/// [`prepared`] in either scene.
pub fn prepared_in(
    scene: BenchScene,
    method: Method,
    n: usize,
    tethers: bool,
    threads: u32,
) -> Simulation {
    let p = scene_params(scene, method, n, tethers, threads);
    let mut sim = Simulation::new(p).expect("benchmark parameters are valid");
    // The rows report each stage's share.
    sim.set_stage_timing(true);
    let warmup = match scene {
        BenchScene::PaperFrame => WARMUP_FRAMES,
        BenchScene::Settled => SETTLED_WARMUP_FRAMES,
    };
    for _ in 0..warmup {
        sim.step(&FrameInput::default());
    }
    sim
}

/// One timed run of a row's frames: the solver's seconds, the stage times summed, the
/// constraint sweeps summed, and the quality numbers.
struct Timed {
    seconds: f64,
    stages: StageTimes,
    sweeps: u64,
    row: Row,
}

/// One benchmark row: `frames` measured frames of `method` under `force` on an `n × n` cloth.
#[derive(Debug, Clone, Copy)]
pub struct RowSpec {
    /// Method preset.
    pub method: Method,
    /// Force in benchmark units.
    pub force: f32,
    /// Grid points per side.
    pub n: usize,
    /// Frames measured.
    pub frames: usize,
    /// Tethers on for the method.
    pub tethers: bool,
    /// Solver threads (0 = automatic).
    pub threads: u32,
    /// The scene.
    pub scene: BenchScene,
}

fn run_once(spec: RowSpec) -> Timed {
    let RowSpec {
        method,
        force,
        n,
        frames,
        tethers,
        threads,
        scene,
    } = spec;
    let mut sim = prepared_in(scene, method, n, tethers, threads);
    let mut solver_time = 0.0f64;
    let mut stages = StageTimes::default();
    let mut sweeps = 0u64;
    let (mut iterations, mut iterations_max) = (0u64, 0u32);
    let (mut max_strain, mut superelastic, mut zigzag) = (f32::NEG_INFINITY, 0.0f64, 0.0f64);
    for frame in 0..frames {
        let input = force_input(force, frame);
        let t = Instant::now();
        let report = sim.step(&input);
        solver_time += t.elapsed().as_secs_f64();
        stages.add(&report.times);
        sweeps += u64::from(report.constraint_sweeps);
        iterations += u64::from(report.constraint_iterations);
        iterations_max = iterations_max.max(report.constraint_iterations);
        let m = sim.strain_metrics();
        max_strain = max_strain.max(m.max_strain);
        superelastic += f64::from(m.superelastic_fraction);
        zigzag += f64::from(m.zigzag);
    }
    let frames_f = frames.max(1) as f64;
    Timed {
        seconds: solver_time,
        stages,
        sweeps,
        row: Row {
            method: method.name().to_string(),
            scene,
            force,
            nx: n,
            ny: n,
            threads: sim.threads(),
            frames_per_sec: frames_f / solver_time.max(1e-12),
            iterations_mean: iterations as f64 / frames_f,
            iterations_max,
            max_strain,
            superelastic_fraction: (superelastic / frames_f) as f32,
            zigzag: (zigzag / frames_f) as f32,
        },
    }
}

/// Run one row [`REPEATS`] times, reporting the median frame rate (the quality numbers are
/// the same every time: the solver is deterministic).
pub fn run_row(spec: RowSpec) -> Row {
    median_run(spec).row
}

/// [`REPEATS`] timed runs of one row; the one with the median solver time.
fn median_run(spec: RowSpec) -> Timed {
    let mut runs: Vec<Timed> = (0..REPEATS).map(|_| run_once(spec)).collect();
    runs.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    runs.swap_remove(REPEATS / 2)
}

/// Warm the caches, the allocator and the clock before the first timed row.
pub fn warm_up(threads: u32) {
    let _ = run_once(RowSpec {
        method: Method::Paper,
        force: 20.0,
        n: 50,
        frames: 60,
        tethers: false,
        threads,
        scene: BenchScene::PaperFrame,
    });
}

/// Run a whole figure for the paper's two methods (and the explicit baseline in 4a).
pub fn run(
    figure: Figure,
    scene: BenchScene,
    frames: usize,
    tethers: bool,
    threads: u32,
    mut progress: impl FnMut(&Row),
) -> Report {
    let methods: &[Method] = match figure {
        Figure::Fig4a => &[Method::Paper, Method::Provot, Method::Explicit],
        Figure::Fig4b => &[Method::Paper, Method::Provot],
    };
    warm_up(threads);
    let mut rows = Vec::new();
    for (force, n) in figure.points() {
        for &method in methods {
            // Large meshes are slow under `provot`; fewer frames keep the sweep short.
            let frames = if n >= 128 {
                frames.div_ceil(4).max(1)
            } else {
                frames
            };
            let row = run_row(RowSpec {
                method,
                force,
                n,
                frames,
                tethers,
                threads,
                scene,
            });
            progress(&row);
            rows.push(row);
        }
    }
    Report {
        scenario: Scenario {
            scene,
            ..scenario(figure, frames, tethers)
        },
        rows,
    }
}

/// The report as an aligned text table.
pub fn table(report: &Report) -> String {
    let mut out = format!(
        "{:<9} {:<11} {:>6} {:>9} {:>7} {:>11} {:>9} {:>8} {:>10} {:>8} {:>7}\n",
        "method",
        "scene",
        "force",
        "mesh",
        "threads",
        "frames/s",
        "iter_mean",
        "iter_max",
        "max_strain",
        "superel",
        "zigzag"
    );
    for r in &report.rows {
        out += &format!(
            "{:<9} {:<11} {:>6} {:>9} {:>7} {:>11.1} {:>9.1} {:>8} {:>10.3} {:>7.1}% {:>7.3}\n",
            r.method,
            r.scene.name(),
            r.force,
            format!("{}x{}", r.nx, r.ny),
            r.threads,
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

/// Constraint iterations over 30 frames of `drive` (after 60 still frames) on a 30 x 30
/// `provot` flag in still air with the iteration cap at 1000, with force distribution on or
/// off: what distribution saves the pass (paper §3.1).
pub fn distribution_iterations(
    distribution: bool,
    aero: f32,
    gravity: f32,
    drive: impl Fn(usize) -> PoleDrive,
) -> u32 {
    let mut p = Params {
        nx: 30,
        ny: 30,
        wind_speed: 0.0,
        gravity,
        ..Params::default()
    };
    p.apply_method(Method::Provot);
    p.max_iterations = 1000;
    p.distribution = distribution;
    p.aero = aero;
    let mut sim = Simulation::new(p).expect("valid parameters");
    for _ in 0..60 {
        sim.step(&FrameInput::default());
    }
    (0..30)
        .map(|f| {
            sim.step(&FrameInput {
                pole: drive(f),
                grab: None,
            })
            .constraint_iterations
        })
        .sum()
}
