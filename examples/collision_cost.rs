//! What the collision stages cost a hanging flag, per frame: self-collision and the
//! contacts (the solid pole's with `solid_pole`), after a warm-up, median of the frames;
//! or, given a scenario, over its frames.
//! Usage: `cargo run --release --example collision_cost -- N THREADS [THICKNESS [SCENARIO.ron]]`.

use drape::model::scenario::{Player, Scenario};
use drape::sim::{FrameInput, Params, Simulation};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(50, |a| a.parse().expect("N"));
    let threads: u32 = args.next().map_or(1, |a| a.parse().expect("THREADS"));
    let thickness: f32 = args
        .next()
        .map_or(drape::sim::params::DEFAULT_THICKNESS, |a| {
            a.parse().expect("THICKNESS")
        });
    let scenario = args
        .next()
        .map(|p| Scenario::load(std::path::Path::new(&p)).expect("a scenario file"));
    let mut params = Params {
        nx: n,
        ny: n,
        threads,
        self_collision: true,
        solid_pole: true,
        thickness,
        ..Params::default()
    };
    if let Some(s) = &scenario {
        s.apply_initial(&mut params).expect("valid scene");
        (params.nx, params.ny, params.threads) = (n, n, threads);
        (params.self_collision, params.solid_pole, params.thickness) = (true, true, thickness);
    }
    let mut sim = Simulation::new(params).expect("valid");
    let (warm, frames) = match &scenario {
        Some(s) => (0, s.frames as usize),
        None if n > 128 => (8, 8),
        None => (60, 60),
    };
    for _ in 0..warm {
        sim.step(&FrameInput::default());
    }
    sim.set_stage_timing(true);
    let mut player = scenario.map(Player::new);
    let (mut collision, mut contacts, mut total) = (Vec::new(), Vec::new(), Vec::new());
    let mut others: [Vec<f64>; 5] = Default::default();
    for _ in 0..frames {
        let t = match &mut player {
            Some(p) => p.step(&mut sim).expect("the scene plays").times,
            None => sim.step(&FrameInput::default()).times,
        };
        collision.push(t.self_collision * 1e3);
        let rest = [
            t.forces,
            t.distribution,
            t.integration,
            t.constraints,
            t.smoothing,
        ];
        for (v, x) in others.iter_mut().zip(rest) {
            v.push(x * 1e3);
        }
        contacts.push(t.contacts * 1e3);
        total.push(t.total() * 1e3);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "{n} x {n}, {} thread(s), {} sub-steps, thickness {} m: self-collision {:.2} ms, contacts {:.2} ms, \
         solver {:.2} ms a frame (median of {frames})",
        sim.threads(),
        sim.params().effective_substeps(),
        sim.params().contact_thickness(),
        median(&mut collision),
        median(&mut contacts),
        median(&mut total)
    );
    let names = [
        "forces",
        "distribution",
        "integration",
        "constraints",
        "smoothing",
    ];
    let rest: Vec<String> = (names.iter().zip(others.iter_mut()))
        .map(|(name, v)| format!("{name} {:.2}", median(v)))
        .collect();
    println!("  other stages (ms, medians): {}", rest.join(", "));
}
