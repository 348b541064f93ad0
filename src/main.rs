//! The `drape` command: the viewer, headless renders and the benchmarks.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use drape::bench::{self, Figure};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// drape: a flag on a pole, simulated with Jeong, Kim, Baek and Ryu (2005).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce the paper's Figure 4: solver frames/s and quality per method.
    Bench(BenchArgs),
}

#[derive(ValueEnum, Clone, Copy, Debug)]
enum FigureArg {
    /// 50 x 50 cloth, force 10..=24 step 2.
    Fig4a,
    /// Force 20, mesh 20^2 ... 80^2, 128^2, 256^2.
    Fig4b,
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
    /// Also draw the figure (frames/s per method) into this PNG file.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
}

fn run_bench(args: &BenchArgs) -> Result<()> {
    let figure = match args.figure {
        FigureArg::Fig4a => Figure::Fig4a,
        FigureArg::Fig4b => Figure::Fig4b,
    };
    let frames = args.frames as usize;
    if !args.json {
        let s = bench::scenario(figure, frames);
        println!(
            "scenario: {:?}, cloth {:.2} m x {:.2} m, mass {} kg, h = {:.4} s, {} warm-up + {} frames \
             (a quarter of that at 128^2 and up)\nforce: {}\n",
            figure, s.cloth_size_m[0], s.cloth_size_m[1], s.mass_kg, s.time_step_s,
            s.warmup_frames, s.frames, s.force
        );
    }
    let report = bench::run(figure, frames, |row| {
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
        drape::plot::plot(&report, path).with_context(|| "writing the benchmark plot")?;
        if !args.json {
            println!("plot written to {}", path.display());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Bench(args)) => run_bench(args),
        None => {
            use clap::CommandFactory;
            let _ = Cli::command().print_help();
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
