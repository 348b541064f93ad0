//! `drape bench scale`: the `paper` preset from 50 x 50 to 512 x 512, frames/s and ns per
//! spring per stage.
use super::*;

/// Mesh sizes of `drape bench scale`.
pub const SCALE_SIZES: [usize; 4] = [50, 128, 256, 512];

/// Nanoseconds per spring in each stage (the constraint pass: per spring visit).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageNs {
    /// Spring, gravity and wind forces, per spring of the mesh.
    pub forces: f64,
    /// The time integrator, per spring of the mesh.
    pub integration: f64,
    /// Provot's pass, per constrained spring visited (sweeps x structural and shear springs).
    pub constraints: f64,
    /// Angle smoothing, per spring of the mesh.
    pub smoothing: f64,
    /// Contacts and the velocity update, per spring of the mesh.
    pub contacts: f64,
}

/// One row of `drape bench scale`.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRow {
    /// Method preset (`paper`, tethers off).
    pub method: String,
    /// Grid points along the width.
    pub nx: usize,
    /// Grid points along the height.
    pub ny: usize,
    /// Solver threads.
    pub threads: usize,
    /// Solver frames per second (median of the repeats).
    pub frames_per_sec: f64,
    /// Time per spring per stage (from the median run).
    pub ns_per_spring: StageNs,
}

/// The whole `drape bench scale` report.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleReport {
    /// The scene (Figure 4's, at force 20).
    pub scenario: Scenario,
    /// One row per mesh size.
    pub rows: Vec<ScaleRow>,
}

/// `paper` (tethers off) at each of [`SCALE_SIZES`] with the Figure 4 scene at force 20.
/// Meshes from 256² up run a quarter of the frames.
pub fn run_scale(threads: u32, frames: usize, mut progress: impl FnMut(&ScaleRow)) -> ScaleReport {
    warm_up(threads);
    let mut rows = Vec::new();
    for n in SCALE_SIZES {
        let frames = if n >= 256 {
            frames.div_ceil(4).max(1)
        } else {
            frames
        };
        let mid = &median_run(RowSpec {
            method: Method::Paper,
            force: 20.0,
            n,
            frames,
            tethers: false,
            threads,
            scene: BenchScene::PaperFrame,
        });
        let springs = crate::sim::testing::spring_count(n, n) as f64 * frames as f64;
        let constrained = crate::sim::testing::constrained_count(n, n) as f64;
        let per = |s: f64| s * 1e9 / springs;
        let row = ScaleRow {
            method: Method::Paper.name().to_string(),
            nx: n,
            ny: n,
            threads: mid.row.threads,
            frames_per_sec: frames as f64 / mid.seconds.max(1e-12),
            ns_per_spring: StageNs {
                forces: per(mid.stages.forces + mid.stages.distribution),
                integration: per(mid.stages.integration),
                constraints: mid.stages.constraints * 1e9
                    / (mid.sweeps as f64 * constrained).max(1.0),
                smoothing: per(mid.stages.smoothing),
                contacts: per(mid.stages.contacts),
            },
        };
        progress(&row);
        rows.push(row);
    }
    ScaleReport {
        scenario: scenario(Figure::Fig4b, frames, false),
        rows,
    }
}

/// The scale report as an aligned text table.
pub fn scale_table(report: &ScaleReport) -> String {
    let mut out = format!(
        "{:<7} {:>9} {:>7} {:>10} {:>8} {:>8} {:>11} {:>8} {:>8}\n",
        "method",
        "mesh",
        "threads",
        "frames/s",
        "forces",
        "integr",
        "constraints",
        "smooth",
        "contacts"
    );
    for r in &report.rows {
        let ns = r.ns_per_spring;
        out += &format!(
            "{:<7} {:>9} {:>7} {:>10.1} {:>8.2} {:>8.2} {:>11.2} {:>8.2} {:>8.2}\n",
            r.method,
            format!("{}x{}", r.nx, r.ny),
            r.threads,
            r.frames_per_sec,
            ns.forces,
            ns.integration,
            ns.constraints,
            ns.smoothing,
            ns.contacts
        );
    }
    out += "(ns per spring per stage; constraints: ns per spring visit)\n";
    out
}
