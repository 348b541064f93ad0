//! Step one benchmark scene for a while, for `perf record` and friends:
//! `cargo run --release --example step -- [method] [n] [frames] [threads]`.

use drape::bench::{force_input, prepared};
use drape::sim::Method;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method: Method = args
        .get(1)
        .map_or("paper", |s| s)
        .parse()
        .unwrap_or(Method::Paper);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(50);
    let frames: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let threads: u32 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut sim = prepared(method, n, false, threads);
    let t = Instant::now();
    for frame in 0..frames {
        sim.step(&force_input(20.0, frame));
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{method} {n}x{n}, {} threads: {frames} frames in {s:.3} s, {:.1} frames/s",
        sim.threads(),
        frames as f64 / s
    );
}
