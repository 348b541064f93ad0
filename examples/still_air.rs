//! Whether a flag comes to rest in still air (a tuning aid): kinetic energy every 30 frames
//! and the worst structural strain over frames 90 to 150, one thread.
//! `cargo run --release --example still_air -- [name=value ...]`.

use drape::sim::{FrameInput, Params, Simulation};

fn main() {
    let mut params = Params {
        wind_speed: 0.0,
        threads: 1,
        ..Params::default()
    };
    for a in std::env::args().skip(1) {
        let (n, v) = a.split_once('=').expect("name=value");
        if let Err(e) = params.set(n, v) {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
    let mut sim = Simulation::new(params).expect("valid parameters");
    let (mut worst, mut energies) = (0.0f32, Vec::new());
    for frame in 1..=150 {
        sim.step(&FrameInput::default());
        let m = sim.metrics();
        if frame > 90 {
            worst = worst.max(m.max_strain);
        }
        if frame == 1 || frame % 30 == 0 {
            energies.push(format!("{:.1e}", m.kinetic_energy));
        }
    }
    println!(
        "kinetic energy at frames 1, 30, 60, 90, 120, 150: {} J; max strain over frames 91..150 {worst:.3}, at 150 {:.3}",
        energies.join(" "),
        sim.metrics().max_strain
    );
}
