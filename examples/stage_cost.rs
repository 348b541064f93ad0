//! Where a scenario's solver time goes: stage times, ms a frame, over the whole scenario.
//!
//! `cargo run --release --example stage_cost -- assets/scenarios/wave.ron solid_pole=true`

use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation, StageTimes};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a scenario file");
    let scenario = Scenario::load(std::path::Path::new(&path)).expect("a scenario file");
    let mut params = Params {
        threads: 1,
        ..Params::default()
    };
    scenario.apply_initial(&mut params).expect("valid scene");
    for a in args {
        let (n, v) = a.split_once('=').expect("name=value");
        params.set(n, v).expect("a valid parameter");
    }
    let frames = scenario.frames as f64;
    let mut sim = Simulation::new(params).expect("valid");
    sim.set_stage_timing(true);
    let mut player = Player::new(scenario);
    let mut t = StageTimes::default();
    for _ in 0..frames as u32 {
        t.add(&player.step(&mut sim).expect("plays").times);
    }
    let ms = |s: f64| s * 1e3 / frames;
    println!(
        "ms a frame: forces {:.2} distr {:.2} integ {:.2} constr {:.2} smooth {:.2} contacts {:.2} self {:.2}",
        ms(t.forces),
        ms(t.distribution),
        ms(t.integration),
        ms(t.constraints),
        ms(t.smoothing),
        ms(t.contacts),
        ms(t.self_collision)
    );
}
