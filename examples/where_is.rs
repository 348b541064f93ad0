//! Print the cloth's centroid and bounds every 10 frames of a scenario (a debugging aid).
//! Usage: `cargo run --release --example where_is -- SCENARIO.ron [name=value ...]`.

use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation};
use glam::Vec3;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a scenario file");
    let scenario = Scenario::load(std::path::Path::new(&path)).unwrap();
    let mut params = Params::default();
    scenario.apply_initial(&mut params).unwrap();
    for a in args {
        let (n, v) = a.split_once('=').expect("name=value");
        params.set(n, v).unwrap();
    }
    let frames = scenario.frames;
    let mut sim = Simulation::new(params).unwrap();
    let mut player = Player::new(scenario);
    for f in 1..=frames {
        player.step(&mut sim).unwrap();
        if f % 10 == 0 {
            let x = sim.positions();
            let c = x.iter().copied().sum::<Vec3>() / x.len() as f32;
            let lo = x.iter().copied().fold(Vec3::MAX, Vec3::min);
            let hi = x.iter().copied().fold(Vec3::MIN, Vec3::max);
            println!("frame {f}: centroid {c:.3}, from {lo:.3} to {hi:.3}");
        }
    }
}
