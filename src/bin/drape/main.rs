//! The `drape` command: the viewer, headless renders and the benchmarks.

mod bench;
mod frames;
mod render;
mod run;

use anyhow::Result;
use clap::{Parser, Subcommand};
use drape::model::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A mistake in how drape was called: reported in one line with exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct UsageError(String);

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
    Bench(bench::BenchArgs),
    /// Step the simulation headlessly and write the last frame (or every frame) as PNG.
    Render(render::RenderArgs),
    /// Step the simulation without a GPU: metrics per frame (CSV), exports (glTF, OBJ).
    Run(run::RunArgs),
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
        Some(Command::Bench(args)) => bench::run_bench(args),
        Some(Command::Render(args)) => render::run_render(args),
        Some(Command::Run(args)) => run::run_headless(args),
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
