//! Where the most stretched structural or shear spring is, frame by frame, in the quality
//! benchmark's wave scene or a scenario file (a tuning aid):
//! `cargo run --release --example worst_spring -- [SCENARIO.ron] [name=value ...]`.

use drape::bench::quality::Scene;
use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation};

fn main() {
    let mut params = Params {
        threads: 1,
        ..Params::default()
    };
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let scenario = match args.first().filter(|a| a.ends_with(".ron")) {
        Some(path) => Scenario::load(std::path::Path::new(path)).expect("a scenario file"),
        None => Scene::Wave.scenario(),
    };
    if args.first().is_some_and(|a| a.ends_with(".ron")) {
        args.remove(0);
    }
    scenario.apply_initial(&mut params).expect("valid scene");
    for a in &args {
        let (n, v) = a.split_once('=').expect("name=value");
        if let Err(e) = params.set(n, v) {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
    let mut sim = Simulation::new(params).expect("valid parameters");
    let frames = scenario.frames;
    let mut player = Player::new(scenario);
    for f in 1..=frames {
        player.step(&mut sim).expect("the scene plays");
        let (grid, x) = (sim.grid(), sim.positions());
        let s = &grid.springs;
        let (worst, strain) = (0..s.shear_end)
            .map(|k| {
                let d = x[s.a[k] as usize].distance(x[s.b[k] as usize]);
                (k, d / s.rest[k] - 1.0)
            })
            .fold((0, f32::MIN), |a, b| if b.1 > a.1 { b } else { a });
        let (a, b) = (s.a[worst] as usize, s.b[worst] as usize);
        let nx = grid.nx;
        println!(
            "frame {f:3}: max strain {strain:.3} at ({}, {})-({}, {})",
            a % nx,
            a / nx,
            b % nx,
            b / nx
        );
    }
}
