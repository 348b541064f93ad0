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
        for f in 1..=420u32 {
            if f == release {
                sim.release();
            }
            sim.step(&FrameInput::default());
            if f == 360 {
                let lying = sim.positions().to_vec();
                for _ in 361..=420 {
                    sim.step(&FrameInput::default());
                }
                let now = sim.positions();
                let (most, at) = now
                    .iter()
                    .zip(&lying)
                    .map(|(a, b)| a.distance(*b))
                    .enumerate()
                    .fold((0.0f32, 0), |m, (i, d)| if d > m.0 { (d, i) } else { m });
                let v = sim.velocities();
                let (fast, fi) = v
                    .iter()
                    .map(|v| v.length())
                    .enumerate()
                    .fold((0.0f32, 0), |m, (i, s)| if s > m.0 { (s, i) } else { m });
                println!(
                    "{n:2}: moved {most:.4} m (point {:?} at {:.3?}), fastest {fast:.4} m/s (point {:?} at {:.3?})",
                    (at % n, at / n),
                    now[at],
                    (fi % n, fi / n),
                    now[fi]
                );
                break;
            }
        }
    }
}
