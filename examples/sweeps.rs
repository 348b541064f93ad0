//! Time the constraint pass alone on a stretched hanging flag: ns per spring visit, best of
//! five runs. `cargo run --release --example sweeps -- [n] [threads]`.

use drape::bench::prepared;
use drape::sim::testing::StepContext;
use drape::sim::testing::{constrained_count, Exec, Points};
use drape::sim::testing::{strain_limit_ordered, ConstraintScratch, RowOrder};
use drape::sim::Method;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(50);
    let threads: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let sim = prepared(Method::Paper, n, false, threads);
    let origin = sim.positions()[0];
    let stretched: Vec<_> = sim
        .positions()
        .iter()
        .map(|p| origin + (*p - origin) * 1.2)
        .collect();
    let mut weights = vec![1.0f32; stretched.len()];
    for &s in &sim.grid().attached {
        weights[s as usize] = 0.0;
    }
    let exec = Exec::for_mesh(threads, stretched.len());
    let mut start = Points::default();
    start.load(&stretched);
    for order in [RowOrder::Banded, RowOrder::RedBlack] {
        let mut best = f64::MAX;
        let mut scratch = ConstraintScratch::default();
        for _ in 0..5 {
            let reps = (2_000_000 / (n * n)).max(3);
            let mut x = start.clone();
            let (mut sweeps, mut secs) = (0u64, 0.0);
            for _ in 0..reps {
                x.copy_from(&start);
                let t = Instant::now();
                let ctx = StepContext::new(&exec, sim.grid(), sim.params(), 1.0 / 30.0, &weights);
                let r = strain_limit_ordered(&ctx, &mut x, 0.1, 10, &mut scratch, order);
                secs += t.elapsed().as_secs_f64();
                sweeps += u64::from(r.sweeps);
            }
            best = best.min(secs * 1e9 / (sweeps as f64 * constrained_count(n, n) as f64));
        }
        println!("{n}x{n} {threads} threads {order:?}: {best:.3} ns per spring visit");
    }
}
