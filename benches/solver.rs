//! Criterion benchmarks of one full solver frame: the paper's Figure 4a (50 x 50, force
//! 10..=24) and 4b (force 20, mesh 20^2 ... 256^2), for the `paper` and `provot` methods.
//! The scenario is `drape::bench`'s, the same as `drape bench`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use drape::bench::{force_input, prepared};
use drape::sim::Method;
use std::hint::black_box;
use std::time::Duration;

fn frame_bench(c: &mut Criterion, group: &str, points: &[(f32, usize)]) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for &(force, n) in points {
        for method in [Method::Paper, Method::Provot] {
            let id = BenchmarkId::new(method.name(), format!("force{force}_{n}x{n}"));
            g.bench_function(id, |b| {
                let mut sim = prepared(method, n, false, 1);
                let mut frame = 0usize;
                b.iter(|| {
                    let report = sim.step(&force_input(force, frame));
                    frame += 1;
                    black_box(report)
                });
            });
        }
    }
    g.finish();
}

fn fig4a(c: &mut Criterion) {
    let points: Vec<(f32, usize)> = (10..=24).step_by(2).map(|f| (f as f32, 50)).collect();
    frame_bench(c, "fig4a", &points);
}

fn fig4b(c: &mut Criterion) {
    let points: Vec<(f32, usize)> = [20, 30, 40, 50, 60, 70, 80, 128, 256]
        .into_iter()
        .map(|n| (20.0, n))
        .collect();
    frame_bench(c, "fig4b", &points);
}

criterion_group!(benches, fig4a, fig4b);
criterion_main!(benches);
