//! What `run` and `render` share: the scenario and parameters, one frame's step (with a
//! compared flag), the metrics CSV and the checks before writing files.

use crate::UsageError;
use anyhow::Result;
use drape::model::compare::Side;
use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation};
use std::io::Write;
use std::path::Path;

/// Parameters from the scenario's `set` list, then each `--set name=value` in order.
pub(crate) fn render_params(scenario: &Scenario, sets: &[String]) -> Result<Params> {
    let mut params = Params::default();
    scenario
        .apply_initial(&mut params)
        .map_err(|e| UsageError(e.to_string()))?;
    apply_sets(&mut params, sets)?;
    Ok(params)
}

/// Each `--set name=value` in order, or a usage error naming the bad one.
pub(crate) fn apply_sets(params: &mut Params, sets: &[String]) -> Result<()> {
    for s in sets {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| UsageError(format!("--set '{s}' must look like name=value")))?;
        params
            .set(name.trim(), value)
            .map_err(|e| UsageError(format!("--set {s}: {e}")))?;
    }
    Ok(())
}

/// The scenario, parameters and frame count shared by `run` and `render`.
pub(crate) fn prepare_run(
    scenario: Option<&Path>,
    sets: &[String],
    threads: Option<u32>,
    frames: Option<u32>,
) -> Result<(Scenario, Params, u32)> {
    let scenario = match scenario {
        Some(path) => Scenario::load(path).map_err(|e| UsageError(e.to_string()))?,
        None => Scenario::default(),
    };
    let mut params = render_params(&scenario, sets)?;
    scenario
        .check_grid((params.nx, params.ny))
        .map_err(|e| UsageError(e.to_string()))?;
    if let Some(threads) = threads {
        params
            .set("threads", &threads.to_string())
            .map_err(|e| UsageError(format!("--threads: {e}")))?;
    }
    let frames = frames.unwrap_or(scenario.frames);
    Ok((scenario, params, frames))
}

/// Where `--metrics` rows go: a file, or standard output for `-`; with a `side` column
/// first when two flags are compared.
pub(crate) struct MetricsSink {
    pub(crate) out: Box<dyn Write>,
    sides: bool,
}

impl MetricsSink {
    fn open(path: &Path, sides: bool) -> Result<MetricsSink> {
        let out: Box<dyn Write> = if path == Path::new("-") {
            Box::new(std::io::stdout().lock())
        } else {
            check_writable_dir(path, "the metrics")?;
            let file = std::fs::File::create(path)
                .map_err(|e| anyhow::anyhow!("cannot write metrics {}: {e}", path.display()))?;
            Box::new(std::io::BufWriter::new(file))
        };
        let mut sink = MetricsSink { out, sides };
        let side = if sides { "side," } else { "" };
        writeln!(sink.out, "{side}{}", drape::bench::quality::CSV_HEADER)?;
        Ok(sink)
    }

    fn row(&mut self, side: &str, row: &drape::bench::quality::FrameRow) -> Result<()> {
        if self.sides {
            write!(self.out, "{side},")?;
        }
        writeln!(self.out, "{}", row.csv())?;
        Ok(())
    }

    /// The frame's row, and the compared flag's after it (with its solver time).
    pub(crate) fn rows(
        &mut self,
        sim: &Simulation,
        report: &drape::sim::StepReport,
        ms: f64,
        side: Option<(&Side, f64)>,
    ) -> Result<()> {
        self.row(
            "left",
            &drape::bench::quality::FrameRow::after_step(sim, report, ms),
        )?;
        if let Some((side, ms)) = side {
            let row = drape::bench::quality::FrameRow::after_step(&side.sim, &side.report, ms);
            self.row("right", &row)?;
        }
        Ok(())
    }
}

/// The second flag of `--compare`, if asked for, over `params`.
pub(crate) fn compare_side(text: Option<&str>, params: &Params) -> Result<Option<Side>> {
    text.map(|t| Side::new(params, t))
        .transpose()
        .map_err(|e| UsageError(format!("--compare: {e}")).into())
}

/// The `--compare` flag and the `--metrics` sink (with a `side` column when comparing).
pub(crate) fn compare_and_metrics(
    compare: Option<&str>,
    params: &Params,
    metrics: Option<&Path>,
) -> Result<(Option<Side>, Option<MetricsSink>)> {
    let side = compare_side(compare, params)?;
    let sink = metrics
        .map(|p| MetricsSink::open(p, side.is_some()))
        .transpose()?;
    Ok((side, sink))
}

/// One frame of a run: the scenario's events, then the compared flag (if any) and the
/// first flag stepped with the same input; each one's report and solver time, ms.
pub(crate) fn step_frame(
    player: &mut Player,
    sim: &mut Simulation,
    side: Option<&mut Side>,
) -> Result<(drape::sim::StepReport, f64, f64)> {
    let start = std::time::Instant::now();
    let input = player.prepare(sim).map_err(|e| UsageError(e.to_string()))?;
    let mut ms = start.elapsed().as_secs_f64() * 1e3;
    let mut side_ms = 0.0;
    if let Some(side) = side {
        let t = std::time::Instant::now();
        side.step_beside(sim, &input)
            .map_err(|e| UsageError(format!("--compare: {e}")))?;
        side_ms = t.elapsed().as_secs_f64() * 1e3;
    }
    let t = std::time::Instant::now();
    let report = sim.step(&input);
    ms += t.elapsed().as_secs_f64() * 1e3;
    Ok((report, ms, side_ms))
}

pub(crate) fn check_writable_dir(path: &Path, what: &str) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let meta = std::fs::metadata(dir)
        .map_err(|e| anyhow::anyhow!("cannot write {what} {}: {e}", path.display()))?;
    if !meta.is_dir() || meta.permissions().readonly() {
        anyhow::bail!(
            "cannot write {what} {}: {} is not a writable directory",
            path.display(),
            dir.display()
        );
    }
    Ok(())
}

pub(crate) fn save_png(image: &image::RgbaImage, path: &Path) -> Result<()> {
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("cannot write PNG {}: {e}", path.display()))
}

/// Say so when the simulation went non-finite and was restored.
pub(crate) fn warn_recoveries(sim: &Simulation) {
    if sim.recoveries() > 0 {
        log::warn!(
            "the simulation went non-finite {} times and was restored",
            sim.recoveries()
        );
    }
}
