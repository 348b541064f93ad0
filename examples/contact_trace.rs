//! A contact scene frame by frame (a tuning aid): solver and contact-stage ms, contacts,
//! points in impact zones, strain, the exact crossing counts and kinetic energy. `cargo run --release --example contact_trace -- SCENE [FROM-TO] [name=value ...]`,
//! SCENE one of `drape bench contact`'s (hang, wave, yank, fold, wrap, drop, still).

use drape::bench::contact::contact_scene;
use drape::model::scenario::Player;
use drape::sim::{Params, Simulation};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let name = args.next().expect("a scene name");
    let scenario = contact_scene(&name).expect("a scene of drape bench contact");
    let window = args
        .peek()
        .and_then(|a| a.split_once('-'))
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)));
    if window.is_some() {
        args.next();
    }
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
    let mut sim = Simulation::new(params).expect("valid parameters");
    sim.set_stage_timing(true);
    let mut player = Player::new(scenario);
    println!("frame ms contact_ms contacts zoned strain self pole energy");
    for frame in 1..=to {
        let t = Instant::now();
        let r = player.step(&mut sim).expect("the scene plays");
        let ms = t.elapsed().as_secs_f64() * 1e3;
        if frame < from || std::env::var_os("TRACE_NO_METRICS").is_some() {
            continue;
        }
        let m = sim.metrics();
        println!(
            "{frame} {ms:.2} {:.2} {} {} {:.3} {} {} {:.2e}",
            (r.times.self_collision + r.times.contacts) * 1e3,
            r.self_contacts,
            r.untangle_zoned,
            m.max_strain,
            m.self_intersections,
            m.pole_crossings,
            m.kinetic_energy
        );
    }
}
