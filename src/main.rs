//! The `drape` command: the viewer, headless renders and the benchmarks.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use drape::bench::{self, Figure};
use drape::model::compare::{status_text, Side};
use drape::model::scenario::{Player, Scenario};
use drape::model::{FrameOptions, SceneView, ViewMode};
use drape::render::headless::{self, Headless};
use drape::render::side_by_side::SideBySide;
use drape::sim::{Params, Simulation};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A mistake in how drape was called: reported in one line with exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct UsageError(String);

/// drape: a flag on a pole, simulated with Jeong, Kim, Baek and Ryu (2005).
///
/// With no sub-command, opens the interactive viewer.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    /// Open the viewer playing this scenario file (RON).
    #[arg(long, value_name = "FILE.ron")]
    scenario: Option<PathBuf>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce the paper's Figure 4 (solver frames/s and quality per method), or time the
    /// renderer.
    Bench(BenchArgs),
    /// Step the simulation headlessly and write the last frame (or every frame) as PNG.
    Render(RenderArgs),
    /// Step the simulation without a GPU and write one CSV row of metrics per frame.
    Run(RunArgs),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// A scenario file (RON) scripting pole moves, forces, grabs and parameter changes.
    #[arg(long, value_name = "FILE.ron")]
    scenario: Option<PathBuf>,
    /// Frames to simulate, 1..=100000 (default: the scenario's, else 90).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: Option<u32>,
    /// Set a parameter by its field name, e.g. --set method=xpbd --set nx=30 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Solver threads, 0..=256 (0 = automatic); the same as --set threads=N.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=256))]
    threads: Option<u32>,
    /// Where to write the per-frame metrics CSV; `-` writes to standard output.
    #[arg(long, value_name = "FILE.csv")]
    metrics: Option<PathBuf>,
    /// Write the run as a glTF 2.0 binary: the cloth (a morph target a frame, played by one
    /// animation), the pole and the flag's texture; at most 2000 frames.
    #[arg(long, value_name = "FILE.glb")]
    export: Option<PathBuf>,
    /// Write the run as an OBJ sequence: DIR/frame_0001.obj, ..., drape.mtl and flag.png.
    #[arg(long, value_name = "DIR")]
    export_dir: Option<PathBuf>,
    /// Use this PNG or JPEG as the exported flag's texture.
    #[arg(long, value_name = "PATH")]
    texture: Option<PathBuf>,
    /// Run a second flag beside the first with these settings over the same parameters,
    /// e.g. "method=paper,alpha=1"; --metrics then writes both, with a `side` column.
    #[arg(long, value_name = "NAME=VALUE,...")]
    compare: Option<String>,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq)]
enum ViewArg {
    /// Textured and lit.
    Shaded,
    /// Shaded with the grid lines drawn over it.
    Wireframe,
    /// Strain heat-map with a legend.
    Strain,
}

#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// The PNG to write (the last frame).
    #[arg(long, value_name = "FILE.png")]
    out: Option<PathBuf>,
    /// Image width in pixels, 16..=8192.
    #[arg(long, default_value_t = 960, value_parser = clap::value_parser!(u32).range(16..=8192))]
    width: u32,
    /// Image height in pixels, 16..=8192.
    #[arg(long, default_value_t = 540, value_parser = clap::value_parser!(u32).range(16..=8192))]
    height: u32,
    /// Frames to simulate, 1..=100000 (default: the scenario's, else 90).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: Option<u32>,
    /// A scenario file (RON) scripting pole moves, forces, grabs and parameter changes.
    #[arg(long, value_name = "FILE.ron")]
    scenario: Option<PathBuf>,
    /// Set a parameter by its field name, e.g. --set k=0.1 --set nx=30 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// How to draw the cloth.
    #[arg(long, value_enum, default_value_t = ViewArg::Shaded)]
    view: ViewArg,
    /// Also write every frame as DIR/frame_0001.png, ... (for a video).
    #[arg(long, value_name = "DIR")]
    frames_dir: Option<PathBuf>,
    /// Use this PNG or JPEG as the flag's texture.
    #[arg(long, value_name = "PATH")]
    texture: Option<PathBuf>,
    /// Draw the viewer's side panel into the last frame too (the whole window layout).
    #[arg(long)]
    ui: bool,
    /// Solver threads, 0..=256 (0 = automatic); the same as --set threads=N.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=256))]
    threads: Option<u32>,
    /// Also write one CSV row of metrics per frame here (`-` for standard output).
    #[arg(long, value_name = "FILE.csv")]
    metrics: Option<PathBuf>,
    /// Draw a second flag beside the first with these settings over the same parameters,
    /// e.g. "method=paper,alpha=1" (the viewer's Compare).
    #[arg(long, value_name = "NAME=VALUE,...")]
    compare: Option<String>,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq)]
enum SceneArg {
    /// One step per frame with the paper's spring constant (the cloth hangs past τc).
    PaperFrame,
    /// drape's sub-steps and stiffness: at rest the cloth satisfies τc.
    Settled,
}

#[derive(ValueEnum, Clone, Copy, Debug)]
enum FigureArg {
    /// 50 x 50 cloth, force 10..=24 step 2.
    Fig4a,
    /// Force 20, mesh 20^2 ... 80^2, 128^2, 256^2.
    Fig4b,
    /// Offscreen render time at 1280 x 720 for 50 x 50 and 256 x 256 meshes.
    Render,
    /// `paper` at 50^2, 128^2, 256^2 and 512^2: frames/s and ns per spring per stage.
    Scale,
    /// Quality against time: paper, provot, xpbd and drape over a sweep of sub-steps and
    /// passes, in the hang, wave and fall scenes.
    Quality,
    /// Contact with the defaults: time, contact time, crossings and strain in hang, wave,
    /// yank, fold, wrap, drop and still air.
    Contact,
    /// The flag in winds of 0 to 20 m/s and the wave, per method (drape, xpbd, paper):
    /// strain, time, effort and how the flag streams.
    Weather,
}

#[derive(clap::Args, Debug)]
struct BenchArgs {
    /// Which figure to reproduce.
    figure: FigureArg,
    /// Frames measured per row (after a 30-frame warm-up); 1..=100000.
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: u32,
    /// Print exactly one JSON object {"scenario": ..., "rows": [...]} instead of a table.
    #[arg(long)]
    json: bool,
    /// Also draw the figure into this PNG file (frames/s per method; for scale, per thread
    /// count, running one thread and all cores).
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// Turn tethers on for every method (the viewer's setting; off is the paper's methods).
    #[arg(long)]
    tethers: bool,
    /// Solver threads, 0..=256 (0 = automatic: one below 256 x 256 points, else one per core;
    /// quality: one).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=256))]
    threads: u32,
    /// The scene of fig4a and fig4b: the paper's frame, or the flag settled within τc under
    /// the drape preset's sub-steps and stiffness.
    #[arg(long, value_enum, default_value_t = SceneArg::PaperFrame)]
    scene: SceneArg,
    /// Grid points per side for `quality` and `contact`, 4..=512.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(4..=512))]
    mesh: u32,
    /// For `contact`: set a parameter on top of the defaults before each scene's own, e.g.
    /// --set self_collision=true (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

fn run_bench(args: &BenchArgs) -> Result<()> {
    if !args.set.is_empty() && !matches!(args.figure, FigureArg::Contact) {
        return Err(UsageError("--set goes with contact".into()).into());
    }
    if args.scene != SceneArg::PaperFrame
        && !matches!(args.figure, FigureArg::Fig4a | FigureArg::Fig4b)
    {
        return Err(UsageError("--scene goes with fig4a or fig4b".into()).into());
    }
    let figure = match args.figure {
        FigureArg::Fig4a => Figure::Fig4a,
        FigureArg::Fig4b => Figure::Fig4b,
        FigureArg::Render => return run_render_bench(args),
        FigureArg::Scale => return run_scale_bench(args),
        FigureArg::Quality => return run_quality_bench(args),
        FigureArg::Contact => return run_contact_bench(args),
        FigureArg::Weather => return run_weather_bench(args),
    };
    let frames = args.frames as usize;
    let scene = match args.scene {
        SceneArg::PaperFrame => bench::BenchScene::PaperFrame,
        SceneArg::Settled => bench::BenchScene::Settled,
    };
    if !args.json {
        let s = bench::scenario(figure, frames, args.tethers);
        println!(
            "scenario: {:?}, scene {}, cloth {:.2} m x {:.2} m, mass {} kg, h = {:.4} s, {} warm-up + {} frames \
             (a quarter of that at 128^2 and up)\nforce: {}\n",
            figure, scene.name(), s.cloth_size_m[0], s.cloth_size_m[1], s.mass_kg, s.time_step_s,
            if scene == bench::BenchScene::Settled { bench::SETTLED_WARMUP_FRAMES } else { s.warmup_frames }, s.frames, s.force
        );
    }
    let report = bench::run(figure, scene, frames, args.tethers, args.threads, |row| {
        if !args.json {
            eprint!(
                "\r{} force {} mesh {}x{} done   ",
                row.method, row.force, row.nx, row.ny
            );
            let _ = std::io::stderr().flush();
        }
    });
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        eprintln!();
        print!("{}", bench::table(&report));
    }
    if let Some(path) = &args.plot {
        write_plot(path, args.json, "writing the benchmark plot", |p| {
            drape::plot::plot(&report, p)
        })?;
    }
    Ok(())
}

fn run_scale_bench(args: &BenchArgs) -> Result<()> {
    refuse_tethers(
        args,
        "--tethers goes with fig4a or fig4b; scale runs the paper's method as is",
    )?;
    // With --plot, one run per thread count (one, and the machine's cores), for the figure.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    let mut counts = vec![args.threads];
    if args.plot.is_some() {
        counts = vec![1, cores.max(2)];
    }
    let mut reports = Vec::new();
    for threads in counts {
        let report = bench::run_scale(threads, args.frames as usize, |row| {
            if !args.json {
                eprint!(
                    "\rmesh {}x{}, {} threads done   ",
                    row.nx, row.ny, row.threads
                );
                let _ = std::io::stderr().flush();
            }
        });
        reports.push(report);
    }
    if args.json {
        let rows: Vec<_> = reports.iter().flat_map(|r| r.rows.clone()).collect();
        let out = serde_json::json!({ "scenario": reports[0].scenario, "rows": rows });
        println!("{out}");
    } else {
        eprintln!();
        println!(
            "scenario: Figure 4's at force 20, paper method, tethers off; {} frames per row \
             (a quarter at 256^2 and up), median of {} runs\n",
            args.frames,
            bench::REPEATS
        );
        for r in &reports {
            print!("{}", bench::scale_table(r));
        }
    }
    if let Some(path) = &args.plot {
        write_plot(path, args.json, "writing the scale plot", |p| {
            drape::plot::scale_plot(&reports, p)
        })?;
    }
    Ok(())
}

/// The defaults on the benchmark's `--mesh`, on `threads` solver threads.
fn mesh_params(args: &BenchArgs, threads: u32) -> Params {
    Params {
        nx: args.mesh as usize,
        ny: args.mesh as usize,
        threads,
        ..Params::default()
    }
}

/// `--threads`, or one thread (the benchmarks that compare methods on one core).
fn one_thread_unless_told(args: &BenchArgs) -> u32 {
    if args.threads == 0 {
        1
    } else {
        args.threads
    }
}

fn run_quality_bench(args: &BenchArgs) -> Result<()> {
    refuse_tethers(
        args,
        "--tethers goes with fig4a or fig4b; each quality method sets its own",
    )?;
    let base = mesh_params(args, one_thread_unless_told(args));
    let report = drape::quality::run_quality(&base, |row| {
        if !args.json {
            eprint!(
                "\r{} {}x{} {} done     ",
                row.method,
                row.substeps,
                row.iterations,
                row.scene.name()
            );
            let _ = std::io::stderr().flush();
        }
    })
    .map_err(|e| UsageError(e.to_string()))?;
    print_report(args, &report, || {
        format!(
            "scenes: hang (wind 6 m/s, gusts 0.3, frames 90-150 measured), wave (the wave \
             scenario, 120 frames), fall (still air from the flat start, fall ratio after 5 \
             frames); {0}x{0} cloth, {1} thread(s); ms/frame is the median frame\n\n{2}",
            report.n,
            report.threads,
            drape::quality::quality_table(&report)
        )
    })?;
    if let Some(path) = &args.plot {
        write_plot(path, args.json, "writing the quality plot", |p| {
            drape::plot::quality_plot(&report, p)
        })?;
    }
    Ok(())
}

fn run_contact_bench(args: &BenchArgs) -> Result<()> {
    refuse_tethers(
        args,
        "--tethers goes with fig4a or fig4b; contact runs the defaults",
    )?;
    if args.plot.is_some() {
        return Err(UsageError("--plot does not go with contact: it prints a table".into()).into());
    }
    let mut base = mesh_params(args, args.threads);
    apply_sets(&mut base, &args.set)?;
    let report = drape::contact_bench::run_contact(&base, |row| {
        if !args.json {
            eprint!("\r{} done     ", row.scene);
            let _ = std::io::stderr().flush();
        }
    })
    .map_err(|e| UsageError(e.to_string()))?;
    print_report(args, &report, || {
        let with = if args.set.is_empty() {
            String::new()
        } else {
            format!(" with {}", args.set.join(", "))
        };
        format!(
            "{0}x{0} cloth, {1} thread(s), the defaults{with}; crossings counted exactly every \
             frame\n\n{2}",
            report.n,
            report.threads,
            drape::contact_bench::contact_table(&report)
        )
    })
}

fn run_weather_bench(args: &BenchArgs) -> Result<()> {
    refuse_tethers(
        args,
        "--tethers goes with fig4a or fig4b; each method sets its own",
    )?;
    let base = mesh_params(args, one_thread_unless_told(args));
    let report = drape::weather::run_weather(&base, |row| {
        if !args.json {
            eprint!("\r{} {} {} m/s done     ", row.method, row.scene, row.wind);
            let _ = std::io::stderr().flush();
        }
    })
    .map_err(|e| UsageError(e.to_string()))?;
    print_report(args, &report, || {
        format!(
            "hang: gusts 0.3, heading -20°, frames 90-150 measured; wave: the wave scenario, \
             120 frames; {0}x{0} cloth, {1} thread(s)\n\n{2}",
            report.n,
            report.threads,
            drape::weather::weather_table(&report)
        )
    })?;
    if let Some(path) = &args.plot {
        write_plot(path, args.json, "writing the weather plot", |p| {
            drape::plot::weather_plot(&report, p)
        })?;
    }
    Ok(())
}

fn run_render_bench(args: &BenchArgs) -> Result<()> {
    if args.plot.is_some() {
        return Err(
            UsageError("--plot draws Figure 4 only; use it with fig4a or fig4b".into()).into(),
        );
    }
    let report = drape::bench::bench_render(args.frames as usize, 1280, 720)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "scenario: {} ({} frames per row after {} warm-up, 1280 x 720, {}x MSAA, shaded view, \
             solver stepped between frames but not timed)\n",
            report.scenario.adapter,
            report.scenario.frames,
            report.scenario.warmup_frames,
            report.scenario.samples
        );
        println!(
            "{:>9} {:>11} {:>10} {:>10}",
            "mesh", "size", "frames/s", "ms/frame"
        );
        for r in &report.rows {
            println!(
                "{:>9} {:>11} {:>10.1} {:>10.2}",
                format!("{}x{}", r.nx, r.ny),
                format!("{}x{}", r.width, r.height),
                r.frames_per_sec,
                1000.0 / r.frames_per_sec
            );
        }
    }
    Ok(())
}

/// Parameters from the scenario's `set` list, then each `--set name=value` in order.
fn render_params(scenario: &Scenario, sets: &[String]) -> Result<Params> {
    let mut params = Params::default();
    scenario
        .apply_initial(&mut params)
        .map_err(|e| UsageError(e.to_string()))?;
    apply_sets(&mut params, sets)?;
    Ok(params)
}

/// Each `--set name=value` in order, or a usage error naming the bad one.
fn apply_sets(params: &mut Params, sets: &[String]) -> Result<()> {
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
fn prepare_run(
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
struct MetricsSink {
    out: Box<dyn Write>,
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
        writeln!(sink.out, "{side}{}", drape::quality::CSV_HEADER)?;
        Ok(sink)
    }

    fn row(&mut self, side: &str, row: &drape::quality::FrameRow) -> Result<()> {
        if self.sides {
            write!(self.out, "{side},")?;
        }
        writeln!(self.out, "{}", row.csv())?;
        Ok(())
    }

    /// The frame's row, and the compared flag's after it (with its solver time).
    fn rows(
        &mut self,
        sim: &Simulation,
        report: &drape::sim::StepReport,
        ms: f64,
        side: Option<(&Side, f64)>,
    ) -> Result<()> {
        self.row(
            "left",
            &drape::quality::FrameRow::after_step(sim, report, ms),
        )?;
        if let Some((side, ms)) = side {
            let row = drape::quality::FrameRow::after_step(&side.sim, &side.report, ms);
            self.row("right", &row)?;
        }
        Ok(())
    }
}

/// The second flag of `--compare`, if asked for, over `params`.
fn compare_side(text: Option<&str>, params: &Params) -> Result<Option<Side>> {
    text.map(|t| Side::new(params, t))
        .transpose()
        .map_err(|e| UsageError(format!("--compare: {e}")).into())
}

/// The `--compare` flag and the `--metrics` sink (with a `side` column when comparing).
fn compare_and_metrics(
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
fn step_frame(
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

fn run_headless(args: &RunArgs) -> Result<()> {
    if args.metrics.is_none() && args.export.is_none() && args.export_dir.is_none() {
        return Err(UsageError(
            "drape run needs --metrics FILE.csv, --export FILE.glb or --export-dir DIR".into(),
        )
        .into());
    }
    let (scenario, params, frames) = prepare_run(
        args.scenario.as_deref(),
        &args.set,
        args.threads,
        args.frames,
    )?;
    if args.export.is_some() && frames as usize > drape::export::MAX_GLB_FRAMES {
        return Err(UsageError(format!(
            "--export holds 1 ..= {} frames; this run has {frames}: use --frames, or \
             --export-dir for an OBJ sequence",
            drape::export::MAX_GLB_FRAMES
        ))
        .into());
    }
    if let Some(path) = &args.export {
        check_writable_dir(path, "the export")?;
    }
    if let Some(dir) = &args.export_dir {
        let probe = if dir.is_dir() {
            dir.join("frame_0001.obj")
        } else {
            dir.clone()
        };
        check_writable_dir(&probe, "the export")?;
    }
    let texture = export_texture(args.texture.as_deref())?;
    let (mut side, mut sink) =
        compare_and_metrics(args.compare.as_deref(), &params, args.metrics.as_deref())?;
    let mut sim = Simulation::new(params).map_err(|e| UsageError(e.to_string()))?;
    let mut player = Player::new(scenario);
    let exporting = args.export.is_some() || args.export_dir.is_some();
    let mut take = drape::export::Take::new(&sim);
    for _ in 0..frames {
        let (report, ms, side_ms) = step_frame(&mut player, &mut sim, side.as_mut())?;
        if let Some(sink) = &mut sink {
            sink.rows(&sim, &report, ms, side.as_ref().map(|s| (s, side_ms)))?;
        }
        if exporting {
            take.capture(&sim).map_err(|e| UsageError(e.to_string()))?;
        }
    }
    if let Some(sink) = &mut sink {
        sink.out.flush()?;
    }
    if let Some(path) = &args.export {
        drape::export::write_glb(&take, &texture, path)?;
    }
    if let Some(dir) = &args.export_dir {
        drape::export::write_obj_sequence(&take, &texture, dir)?;
    }
    warn_recoveries(&sim);
    Ok(())
}

/// The exported flag's texture as PNG bytes: the bundled flag, or `path` re-encoded.
fn export_texture(path: Option<&Path>) -> Result<Vec<u8>> {
    let Some(path) = path else {
        return Ok(headless::FLAG_PNG.to_vec());
    };
    let image = headless::load_texture(path)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("cannot encode texture {}: {e}", path.display()))?;
    Ok(bytes.into_inner())
}

fn check_writable_dir(path: &Path, what: &str) -> Result<()> {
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

fn save_png(image: &image::RgbaImage, path: &Path) -> Result<()> {
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("cannot write PNG {}: {e}", path.display()))
}

fn run_render(args: &RenderArgs) -> Result<()> {
    if args.out.is_none() && args.frames_dir.is_none() {
        return Err(
            UsageError("drape render needs --out FILE.png or --frames-dir DIR".into()).into(),
        );
    }
    let (scenario, params, frames) = prepare_run(
        args.scenario.as_deref(),
        &args.set,
        args.threads,
        args.frames,
    )?;
    if args.ui && args.compare.is_some() {
        return Err(UsageError(
            "--ui draws one flag with the panel; leave out --ui or --compare".into(),
        )
        .into());
    }
    let (mut side, mut sink) =
        compare_and_metrics(args.compare.as_deref(), &params, args.metrics.as_deref())?;
    if let Some(out) = &args.out {
        check_writable_dir(out, "the image")?;
    }
    if let Some(dir) = &args.frames_dir {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create --frames-dir {}", dir.display()))?;
    }
    let options = render_options(args, &scenario);
    let mut sim = Simulation::new(params).map_err(|e| UsageError(e.to_string()))?;
    let mut player = Player::new(scenario);
    let mut pictures = Pictures::new(args, side.is_some())?;
    let bar = progress_bar(frames);
    let mut last = drape::sim::StepReport::default();
    for f in 1..=frames {
        let (report, ms, side_ms) = step_frame(&mut player, &mut sim, side.as_mut())?;
        last = report;
        pictures.last_ms = (ms, side_ms);
        if let Some(sink) = &mut sink {
            sink.rows(&sim, &last, ms, side.as_ref().map(|s| (s, side_ms)))?;
        }
        if let Some(dir) = &args.frames_dir {
            let image = pictures.picture(&sim, side.as_mut(), &options)?;
            save_png(&image, &dir.join(format!("frame_{f:04}.png")))?;
        }
        if let Some(bar) = &bar {
            bar.inc(1);
        }
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if let Some(sink) = &mut sink {
        sink.out.flush()?;
    }
    if let Some(out) = &args.out {
        let image = if args.ui {
            pictures.with_panel(&sim, last, &options)?
        } else {
            pictures.picture(&sim, side.as_mut(), &options)?
        };
        save_png(&image, out)?;
    }
    warn_recoveries(&sim);
    Ok(())
}

/// The camera, view and overlays `--view` and the scenario ask for.
fn render_options(args: &RenderArgs, scenario: &Scenario) -> FrameOptions {
    FrameOptions {
        camera: scenario.camera.unwrap_or_default(),
        view: if args.view == ViewArg::Strain {
            ViewMode::Strain
        } else {
            ViewMode::Shaded
        },
        wireframe: args.view == ViewArg::Wireframe,
        show_attachments: true,
    }
}

/// A progress bar on a terminal, for runs long enough to wait for.
fn progress_bar(frames: u32) -> Option<indicatif::ProgressBar> {
    (std::io::stderr().is_terminal() && frames >= 30).then(|| {
        let bar = indicatif::ProgressBar::new(u64::from(frames));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames ({eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    })
}

/// Say so when the simulation went non-finite and was restored.
fn warn_recoveries(sim: &Simulation) {
    if sim.recoveries() > 0 {
        log::warn!(
            "the simulation went non-finite {} times and was restored",
            sim.recoveries()
        );
    }
}

/// What `drape render` draws with: one flag, or two side by side with `--compare`.
struct Pictures {
    renderer: Headless,
    pair: Option<SideBySide>,
    /// The last frame's solver times, ms: the flag's and the compared one's.
    last_ms: (f64, f64),
}

impl Pictures {
    fn new(args: &RenderArgs, compare: bool) -> Result<Pictures> {
        let flag = match &args.texture {
            Some(path) => headless::load_texture(path)?,
            None => headless::default_flag(),
        };
        let pair = compare
            .then(|| SideBySide::new(args.width, args.height, &flag))
            .transpose()?;
        Ok(Pictures {
            renderer: Headless::new(args.width, args.height, &flag)?,
            pair,
            last_ms: (0.0, 0.0),
        })
    }

    /// The flag now, or both flags side by side.
    fn picture(
        &mut self,
        sim: &Simulation,
        side: Option<&mut Side>,
        options: &FrameOptions,
    ) -> Result<image::RgbaImage> {
        match (&mut self.pair, side) {
            (Some(pair), Some(side)) => render_pair(pair, sim, side, options, self.last_ms),
            _ => Ok(self.renderer.render(&SceneView::of(sim), options)?),
        }
    }

    /// The whole window layout: the flag with the side panel.
    fn with_panel(
        &mut self,
        sim: &Simulation,
        last: drape::sim::StepReport,
        options: &FrameOptions,
    ) -> Result<image::RgbaImage> {
        let mut viewer = drape::model::Viewer::new(sim.params().clone())
            .map_err(|e| UsageError(e.to_string()))?;
        viewer.sim = sim.clone();
        viewer.camera = options.camera;
        viewer.view = options.view;
        viewer.wireframe = options.wireframe;
        viewer.stats.report = last;
        viewer.stats.metrics = sim.metrics();
        let mut panel = drape::ui::PanelState::default();
        Ok(drape::app::offscreen::render_with_panel(
            &mut self.renderer,
            &mut viewer,
            &mut panel,
        )?)
    }
}

/// The two flags of `--compare` side by side, each with its status; `ms` their last solver
/// times.
fn render_pair(
    pair: &mut SideBySide,
    sim: &Simulation,
    side: &mut Side,
    options: &FrameOptions,
    ms: (f64, f64),
) -> Result<image::RgbaImage> {
    let method = sim
        .params()
        .method()
        .map_or("custom", drape::sim::Method::name);
    let status = [
        status_text(method, ms.0, &sim.metrics()),
        status_text(&side.text, ms.1, &side.sim.metrics()),
    ];
    let tau_c = sim.params().tau_c;
    let left = SceneView::of(sim);
    let right = side.scene(1.0, tau_c);
    Ok(pair.render([&left, &right], options, [&status[0], &status[1]])?)
}

fn run_viewer(scenario: Option<&Path>) -> Result<()> {
    let scenario = scenario
        .map(Scenario::load)
        .transpose()
        .map_err(|e| UsageError(e.to_string()))?;
    drape::app::run(drape::app::ViewerOptions { scenario })?;
    Ok(())
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Bench(args)) => run_bench(args),
        Some(Command::Render(args)) => run_render(args),
        Some(Command::Run(args)) => run_headless(args),
        None => run_viewer(cli.scenario.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(if e.is::<UsageError>() { 2 } else { 1 })
        }
    }
}

/// `--tethers` belongs to the Figure 4 benchmarks: elsewhere it is a usage error saying why.
fn refuse_tethers(args: &BenchArgs, why: &str) -> Result<()> {
    if args.tethers {
        return Err(UsageError(why.into()).into());
    }
    Ok(())
}

/// Draw a benchmark's plot into `path` and say where (unless the output is JSON).
/// A benchmark's report: one JSON object with `--json`, else the progress line ended and
/// the `text` (a heading and the table).
fn print_report<R: serde::Serialize>(
    args: &BenchArgs,
    report: &R,
    text: impl FnOnce() -> String,
) -> Result<()> {
    if args.json {
        println!("{}", serde_json::to_string(report)?);
    } else {
        eprintln!();
        print!("{}", text());
    }
    Ok(())
}

fn write_plot(
    path: &Path,
    json: bool,
    what: &str,
    draw: impl FnOnce(&Path) -> Result<(), drape::plot::PlotError>,
) -> Result<()> {
    draw(path).with_context(|| what.to_string())?;
    if !json {
        println!("plot written to {}", path.display());
    }
    Ok(())
}
