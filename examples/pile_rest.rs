//! Whether a flag let go in still air comes to rest on the ground: per mesh size (30 to 60
//! points across, or those listed in `PILE_N`, e.g. `PILE_N=40,45`), the most a point moves
//! between frames 360 and 420 and the fastest point at 420 (a debugging aid: which pile
//! rests varies with the pile, so one mesh size says little).
//! Usage: `cargo run --release --example pile_rest -- [RELEASE_FRAME] [name=value ...]`.

use drape::sim::{FrameInput, Params, Simulation};

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let release: u32 = match args.peek().and_then(|a| a.parse().ok()) {
        Some(f) => {
            args.next();
            f
        }
        None => 20,
    };
    let sets: Vec<String> = args.collect();
    let sizes: Vec<usize> = match std::env::var("PILE_N") {
        Ok(v) => v.split(',').map(|a| a.parse().expect("a size")).collect(),
        Err(_) => vec![30, 40, 45, 50, 60],
    };
    for n in sizes {
        let mut params = Params {
            nx: n,
            ny: n,
            wind_speed: 0.0,
            threads: 1,
            ..Params::default()
        };
        for a in &sets {
            let (k, v) = a.split_once('=').expect("name=value");
            params.set(k, v).expect("a valid parameter");
        }
        let mut sim = Simulation::new(params).expect("valid");
        let mut frame = 0;
        let mut run_to = |sim: &mut Simulation, last: u32| {
            while frame < last {
                frame += 1;
                if frame == release {
                    sim.release();
                }
                sim.step(&FrameInput::default());
            }
        };
        run_to(&mut sim, 360);
        let lying = sim.positions().to_vec();
        run_to(&mut sim, 420);
        let now = sim.positions();
        let (most, at) = largest(now.iter().zip(&lying).map(|(a, b)| a.distance(*b)));
        let (fast, fi) = largest(sim.velocities().iter().map(|v| v.length()));
        println!(
            "{n:2}: moved {most:.4} m (point {:?} at {:.3?}), fastest {fast:.4} m/s (point {:?} at {:.3?})",
            (at % n, at / n),
            now[at],
            (fi % n, fi / n),
            now[fi]
        );
    }
}

/// The largest of `values` and its index (0 for none).
fn largest(values: impl Iterator<Item = f32>) -> (f32, usize) {
    values
        .enumerate()
        .fold((0.0, 0), |m, (i, v)| if v > m.0 { (v, i) } else { m })
}
