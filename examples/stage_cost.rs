//! Where a scenario's solver time goes: stage times, ms a frame, over the whole scenario or
//! the frames `FROM-TO` (counted from 1).
//!
//! `cargo run --release --example stage_cost -- assets/scenarios/wave.ron [75-90] solid_pole=true`

use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation, StageTimes};

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let path = args.next().expect("a scenario file");
    let window = args
        .peek()
        .and_then(|a| a.split_once('-'))
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)));
    if window.is_some() {
        args.next();
    }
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
    let (from, to) = window.unwrap_or((1, scenario.frames));
    let frames = f64::from(to.saturating_sub(from) + 1);
    let mut sim = Simulation::new(params).expect("valid");
    sim.set_stage_timing(true);
    let mut player = Player::new(scenario);
    let mut t = StageTimes::default();
    for f in 1..=to {
        let times = player.step(&mut sim).expect("plays").times;
        if f >= from {
            t.add(&times);
        }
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
