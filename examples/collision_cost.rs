//! What the collision stages cost a hanging flag, per frame: self-collision and the
//! contacts (the solid pole's with `solid_pole`), after a warm-up, median of the frames.
//! Usage: `cargo run --release --example collision_cost -- N THREADS [THICKNESS]`.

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
    let params = Params {
        nx: n,
        ny: n,
        threads,
        self_collision: true,
        solid_pole: true,
        thickness,
        ..Params::default()
    };
    let mut sim = Simulation::new(params).expect("valid");
    let (warm, frames) = if n > 128 { (8, 8) } else { (60, 60) };
    for _ in 0..warm {
        sim.step(&FrameInput::default());
    }
    sim.set_stage_timing(true);
    let (mut collision, mut contacts, mut total) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..frames {
        let t = sim.step(&FrameInput::default()).times;
        collision.push(t.self_collision * 1e3);
        contacts.push(t.contacts * 1e3);
        total.push(t.total() * 1e3);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "{n} x {n}, {} thread(s), {} sub-steps, thickness {thickness} m: self-collision {:.2} ms, contacts {:.2} ms, \
         solver {:.2} ms a frame (median of {frames})",
        sim.threads(),
        sim.params().effective_substeps(),
        median(&mut collision),
        median(&mut contacts),
        median(&mut total)
    );
}
