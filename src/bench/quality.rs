//! Quality against time: the three scenes `drape bench quality` runs (hang, wave, fall), the
//! per-frame metrics row `drape run --metrics` writes, and the measures both share.

use crate::model::scenario::ScenarioError;
use crate::model::scenario::{Player, Scenario};
use crate::sim::{Method, ParamError, Params, Simulation, StepReport};
use serde::Serialize;
use std::time::Instant;

/// The `wave` scenario's text: the pole swung sideways, the paper's use case.
pub const WAVE_SCENARIO: &str = include_str!("../../assets/scenarios/wave.ron");

/// One scene of the quality benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scene {
    /// Hanging in a 6 m/s wind with gusts 0.3; frames 90 to 150 measured.
    Hang,
    /// The `wave` scenario's motion (the pole swung 0.45 m each way, once a second), 120
    /// frames, all measured.
    Wave,
    /// Still air, released from the flat starting pose; 10 frames, the fall ratio after 5.
    Fall,
}

impl Scene {
    /// Every scene, in report order.
    pub const ALL: [Scene; 3] = [Scene::Hang, Scene::Wave, Scene::Fall];

    /// The scene's name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Scene::Hang => "hang",
            Scene::Wave => "wave",
            Scene::Fall => "fall",
        }
    }

    /// Frames stepped, and the first frame (1-based) whose metrics count.
    pub fn frames(self) -> (u32, u32) {
        match self {
            Scene::Hang => (150, 90),
            Scene::Wave => (120, 1),
            Scene::Fall => (10, 1),
        }
    }

    /// The scripted run: the scene's wind and pole motion on top of `params`.
    pub fn scenario(self) -> Scenario {
        match self {
            Scene::Hang => Scenario {
                frames: 150,
                set: vec![
                    ("wind_speed".into(), "6".into()),
                    ("wind_gust".into(), "0.3".into()),
                ],
                ..Scenario::default()
            },
            Scene::Wave => Scenario::parse(WAVE_SCENARIO, "wave.ron")
                .expect("the bundled wave scenario parses"),
            Scene::Fall => Scenario {
                frames: 10,
                set: vec![
                    ("wind_speed".into(), "0".into()),
                    ("wind_gust".into(), "0".into()),
                ],
                ..Scenario::default()
            },
        }
    }
}

/// Frames after which the fall ratio is read.
pub const FALL_FRAMES: u32 = 5;

/// Mean height of the column of points farthest from the pole (the fly edge), m.
pub fn fly_edge_mean_y(sim: &Simulation) -> f32 {
    let g = sim.grid();
    let x = sim.positions();
    let sum: f64 = (0..g.ny)
        .map(|j| f64::from(x[g.index(g.nx - 1, j)].y))
        .sum();
    (sum / g.ny as f64) as f32
}

/// Height of the lowest cloth point, m.
pub fn lowest_y(sim: &Simulation) -> f32 {
    sim.positions()
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min)
}

/// One frame of `drape run --metrics`: the CSV's columns, in order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameRow {
    /// 1-based frame number.
    pub frame: u64,
    /// Simulated time at the frame's end, s.
    pub time_s: f64,
    /// Wall-clock time the solver's step took, ms.
    pub solver_ms: f64,
    /// Largest structural strain.
    pub max_strain: f32,
    /// Fraction of structural springs past τc.
    pub superelastic_fraction: f32,
    /// Mean turning angle along rows and columns, radians.
    pub zigzag: f32,
    /// Kinetic energy, J.
    pub kinetic_energy: f32,
    /// Constraint iterations this frame, summed over sub-steps.
    pub constraint_iterations: u32,
    /// Whether every sub-step's constraint pass converged.
    pub converged: bool,
    /// Non-finite states caught and recovered since the start.
    pub recoveries: u64,
    /// Pole offset from home, m.
    pub pole_x: f32,
    /// Pole offset from home, m.
    pub pole_y: f32,
    /// Pole offset from home, m.
    pub pole_z: f32,
    /// Lowest cloth point, m.
    pub lowest_y: f32,
    /// Mean height of the fly edge (the column farthest from the pole), m.
    pub fly_edge_mean_y: f32,
    /// Edge–triangle pairs of the cloth through itself.
    pub self_intersections: u32,
    /// Cloth edges through the pole.
    pub pole_crossings: u32,
    /// Sub-steps the frame took (more than the preset's while effort follows the load), both
    /// tries of a frame taken again a level up.
    pub substeps: u32,
}

/// The CSV header of [`FrameRow`].
pub const CSV_HEADER: &str = "frame,time_s,solver_ms,max_strain,superelastic_fraction,zigzag,\
kinetic_energy,constraint_iterations,converged,recoveries,pole_x,pole_y,pole_z,lowest_y,\
fly_edge_mean_y,self_intersections,pole_crossings,substeps";

impl FrameRow {
    /// The row for `sim` just after a step that took `solver_ms` and reported `report`.
    pub fn after_step(sim: &Simulation, report: &StepReport, solver_ms: f64) -> FrameRow {
        let m = sim.metrics();
        let pole = sim.pole().offset;
        FrameRow {
            frame: sim.frame(),
            time_s: sim.time(),
            solver_ms,
            max_strain: m.max_strain,
            superelastic_fraction: m.superelastic_fraction,
            zigzag: m.zigzag,
            kinetic_energy: m.kinetic_energy,
            constraint_iterations: report.constraint_iterations,
            converged: report.converged,
            recoveries: sim.recoveries(),
            pole_x: pole.x,
            pole_y: pole.y,
            pole_z: pole.z,
            lowest_y: lowest_y(sim),
            fly_edge_mean_y: fly_edge_mean_y(sim),
            self_intersections: m.self_intersections,
            pole_crossings: m.pole_crossings,
            substeps: report.substeps + report.retaken_substeps,
        }
    }

    /// The row as one CSV line (no newline), columns as in [`CSV_HEADER`].
    pub fn csv(&self) -> String {
        format!(
            "{},{:.6},{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.frame,
            self.time_s,
            self.solver_ms,
            self.max_strain,
            self.superelastic_fraction,
            self.zigzag,
            self.kinetic_energy,
            self.constraint_iterations,
            self.converged,
            self.recoveries,
            self.pole_x,
            self.pole_y,
            self.pole_z,
            self.lowest_y,
            self.fly_edge_mean_y,
            self.self_intersections,
            self.pole_crossings,
            self.substeps
        )
    }
}

/// Measured frames between the exact intersection counts of a quality scene (they cost a
/// few ms at 50 x 50, so not every frame).
pub const COUNT_EVERY: u32 = 10;

/// What one scene measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SceneResult {
    /// Median solver wall-clock time per frame over the scene's frames, ms (the median, as
    /// this machine's timings jump by tens of per cent from frame to frame).
    pub ms_per_frame: f64,
    /// Mean fraction of structural springs past τc over the measured frames.
    pub superelastic_fraction: f32,
    /// Largest structural strain over the measured frames.
    pub max_strain: f32,
    /// Mean zigzag score over the measured frames, radians.
    pub zigzag: f32,
    /// Most edge–triangle pairs of the cloth through itself in the counted frames (every
    /// [`COUNT_EVERY`]-th measured frame and the last, outside the timing).
    pub self_intersections: u32,
    /// Most cloth edges through the pole in the counted frames.
    pub pole_crossings: u32,
    /// The fly edge's mean drop after [`FALL_FRAMES`] frames over ½ g t² (1 = free fall);
    /// measured in the fall scene only (NaN elsewhere).
    pub fall_ratio: f32,
    /// Mean constraint iterations per frame.
    pub iterations_mean: f64,
    /// Recoveries from a non-finite state (0 in a healthy run).
    pub recoveries: u64,
}

/// Run `scene` on `params` (its wind and motion applied on top) and measure it.
pub fn run_scene(params: &Params, scene: Scene) -> Result<SceneResult, ScenarioError> {
    let scenario = scene.scenario();
    let mut p = params.clone();
    let param = |source: ParamError| ScenarioError::Param {
        path: format!("the {scene:?} scene"),
        source,
    };
    scenario.apply_initial(&mut p).map_err(param)?;
    let mut sim = Simulation::new(p).map_err(param)?;
    let (frames, first) = scene.frames();
    let start_y = fly_edge_mean_y(&sim);
    let mut player = Player::new(scenario);
    let (mut times, mut measured, mut iterations) = (Vec::new(), 0u32, 0u64);
    let (mut superelastic, mut zigzag, mut max_strain) = (0.0f64, 0.0f64, f32::NEG_INFINITY);
    let mut fall_ratio = f32::NAN;
    let (mut self_intersections, mut pole_crossings) = (0u32, 0u32);
    for f in 1..=frames {
        let t = Instant::now();
        let report = player.step(&mut sim)?;
        times.push(t.elapsed().as_secs_f64());
        iterations += u64::from(report.constraint_iterations);
        if scene == Scene::Fall && f == FALL_FRAMES {
            let t = f64::from(FALL_FRAMES) * f64::from(sim.params().time_step);
            let free = 0.5 * f64::from(sim.params().gravity) * t * t;
            fall_ratio = (f64::from(start_y - fly_edge_mean_y(&sim)) / free.max(1e-12)) as f32;
        }
        if f >= first {
            let counted = (f - first) % COUNT_EVERY == 0 || f == frames;
            let m = if counted {
                sim.metrics()
            } else {
                sim.strain_metrics()
            };
            self_intersections = self_intersections.max(m.self_intersections);
            pole_crossings = pole_crossings.max(m.pole_crossings);
            superelastic += f64::from(m.superelastic_fraction);
            zigzag += f64::from(m.zigzag);
            max_strain = max_strain.max(m.max_strain);
            measured += 1;
        }
    }
    let n = f64::from(measured.max(1));
    times.sort_by(f64::total_cmp);
    Ok(SceneResult {
        ms_per_frame: times[times.len() / 2] * 1e3,
        superelastic_fraction: (superelastic / n) as f32,
        max_strain,
        zigzag: (zigzag / n) as f32,
        self_intersections,
        pole_crossings,
        fall_ratio,
        iterations_mean: iterations as f64 / f64::from(frames),
        recoveries: sim.recoveries(),
    })
}

/// The budgets `drape bench quality` sweeps for `method`, cheap to expensive:
/// `(substeps, iterations per sub-step)`. The paper's presets keep their own pass (10
/// iterations for `paper`, to convergence with a cap of 200 for `provot`); `xpbd` and
/// `drape` trade sub-steps against passes.
pub fn budgets(method: Method) -> Vec<(u32, u32)> {
    match method {
        Method::Paper => vec![(1, 10), (2, 10), (4, 10), (8, 10), (16, 10)],
        Method::Provot => vec![(1, 200), (2, 200), (4, 200), (8, 200), (16, 200)],
        Method::Explicit => vec![(1, 200), (4, 200), (16, 200)],
        Method::Xpbd => vec![(10, 1), (20, 1), (30, 1), (40, 1), (60, 1), (20, 3)],
        Method::Drape => vec![(8, 1), (12, 1), (16, 1), (20, 1), (30, 1), (12, 2)],
    }
}

/// The methods `drape bench quality` compares.
pub const QUALITY_METHODS: [Method; 4] =
    [Method::Paper, Method::Provot, Method::Xpbd, Method::Drape];

/// One method at one budget in one scene.
#[derive(Debug, Clone, Serialize)]
pub struct QualityRow {
    /// Method preset.
    pub method: String,
    /// Sub-steps per frame (as set; `mesh_scaling` grows them on finer meshes).
    pub substeps: u32,
    /// Constraint iterations per sub-step (the cap, for the paper's presets).
    pub iterations: u32,
    /// Scene name.
    pub scene: Scene,
    /// Median solver time per frame, ms.
    pub ms_per_frame: f64,
    /// Mean fraction of structural springs past τc over the measured frames.
    pub superelastic_fraction: f32,
    /// Largest structural strain over the measured frames.
    pub max_strain: f32,
    /// Mean zigzag score, radians.
    pub zigzag: f32,
    /// The fall scene's fall ratio (NaN, written as null, elsewhere).
    pub fall_ratio: f32,
    /// Most edge–triangle pairs through the cloth in the counted frames.
    pub self_intersections: u32,
    /// Most cloth edges through the pole in the counted frames.
    pub pole_crossings: u32,
}

/// What `drape bench quality` measured, with the scene it ran on.
#[derive(Debug, Clone, Serialize)]
pub struct QualityReport {
    /// Grid points per side.
    pub n: usize,
    /// Solver threads.
    pub threads: u32,
    /// The base parameters every point starts from (before the method and budget).
    pub params: Params,
    /// One row per method, budget and scene.
    pub rows: Vec<QualityRow>,
}

/// Run every method of [`QUALITY_METHODS`] at each of its [`budgets`] in each scene, on
/// `base` (mesh, mass, threads; the method and budget are set per point).
pub fn run_quality(
    base: &Params,
    mut progress: impl FnMut(&QualityRow),
) -> Result<QualityReport, ScenarioError> {
    // Warm the caches, the allocator and the clock before the first timed row.
    let _ = run_scene(&Params::preset(Method::Paper), Scene::Fall)?;
    let mut rows = Vec::new();
    for method in QUALITY_METHODS {
        for (substeps, iterations) in budgets(method) {
            let mut p = base.clone();
            p.apply_method(method);
            p.substeps = substeps;
            p.max_iterations = iterations;
            // The sweep is of the solver's budget: the contact stages take at least their own
            // sub-steps and would fold `drape`'s budgets into one (the README's
            // "Self-collision" measures them).
            (p.self_collision, p.solid_pole) = (false, false);
            for scene in Scene::ALL {
                let r = run_scene(&p, scene)?;
                let row = QualityRow {
                    method: method.name().into(),
                    substeps,
                    iterations,
                    scene,
                    ms_per_frame: r.ms_per_frame,
                    superelastic_fraction: r.superelastic_fraction,
                    max_strain: r.max_strain,
                    zigzag: r.zigzag,
                    fall_ratio: r.fall_ratio,
                    self_intersections: r.self_intersections,
                    pole_crossings: r.pole_crossings,
                };
                progress(&row);
                rows.push(row);
            }
        }
    }
    Ok(QualityReport {
        n: base.nx,
        threads: base.threads,
        params: base.clone(),
        rows,
    })
}

/// The quality report as an aligned text table.
pub fn quality_table(report: &QualityReport) -> String {
    let mut out = format!(
        "{:<7} {:>8} {:>5} {:<5} {:>9} {:>8} {:>10} {:>7} {:>6} {:>6} {:>5}\n",
        "method",
        "substeps",
        "iter",
        "scene",
        "ms/frame",
        "superel",
        "max_strain",
        "zigzag",
        "fall",
        "self",
        "pole"
    );
    for r in &report.rows {
        let fall = if r.fall_ratio.is_nan() {
            "-".to_string()
        } else {
            format!("{:.2}", r.fall_ratio)
        };
        out += &format!(
            "{:<7} {:>8} {:>5} {:<5} {:>9.3} {:>7.2}% {:>10.3} {:>7.3} {:>6} {:>6} {:>5}\n",
            r.method,
            r.substeps,
            r.iterations,
            r.scene.name(),
            r.ms_per_frame,
            r.superelastic_fraction * 100.0,
            r.max_strain,
            r.zigzag,
            fall,
            r.self_intersections,
            r.pole_crossings
        );
    }
    out
}
