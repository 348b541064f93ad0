//! Convergence of the constraint pass in each order, per iteration and per microsecond, from
//! two super-elastic states of the 50 x 50 flag: `pushed`, the `paper` flag of Figure 4 after
//! the warm-up and ten frames at force 20, and `stretched`, the flat starting flag stretched 25 %. Writes `docs/convergence.csv` and `docs/convergence.png`.
//! `cargo run --release --example convergence`.
//!
//! Orders: the reference (storage order, one spring at a time), the fast pass (row springs in
//! two colours, rows between them top to bottom, banded), the same with red-black rows, and
//! Jacobi with averaged corrections (ω = 1) and over-relaxed (ω = 1.5), written plainly here
//! since it lost per iteration.

use drape::bench::{force_input, prepared};
use drape::sim::testing::StepContext;
use drape::sim::testing::{strain_limit_ordered, ConstraintScratch, RowOrder};
use drape::sim::testing::{Exec, Points};
use drape::sim::ClothGrid;
use drape::sim::{reference, Method};
use glam::Vec3;
use plotters::prelude::*;
use std::time::Instant;

const MAX_ITERATIONS: u32 = 200;
const TAU_C: f32 = 0.1;

/// Root mean square of the strain past τc over structural and shear springs with a free end
/// (springs within the limit count as 0). The maximum says less: one spring caught across
/// the pole dominates it.
fn residual(grid: &ClothGrid, x: &[Vec3], held: &[bool]) -> f64 {
    let s = &grid.springs;
    let excess: Vec<f64> = (0..s.constrained_len())
        .filter(|&i| !(held[s.a[i] as usize] && held[s.b[i] as usize]))
        .map(|i| {
            let strain = x[s.a[i] as usize].distance(x[s.b[i] as usize]) / s.rest[i] - 1.0;
            f64::from((strain - TAU_C).max(0.0))
        })
        .collect();
    (excess.iter().map(|e| e * e).sum::<f64>() / excess.len().max(1) as f64).sqrt()
}

/// One Jacobi sweep: every spring's correction from the same positions, each point moved by
/// `omega` times the mean of its corrections.
fn jacobi_sweep(
    grid: &ClothGrid,
    x: &mut [Vec3],
    held: &[bool],
    omega: f32,
    acc: &mut Vec<(Vec3, u32)>,
) {
    let s = &grid.springs;
    acc.clear();
    acc.resize(x.len(), (Vec3::ZERO, 0));
    for i in 0..s.constrained_len() {
        let (a, b) = (s.a[i] as usize, s.b[i] as usize);
        let d = x[b] - x[a];
        let len = d.length();
        let limit = (1.0 + TAU_C) * s.rest[i];
        if len <= limit * 1.001 || (held[a] && held[b]) {
            continue;
        }
        let c = d * ((len - limit) / len);
        let (wa, wb) = (!held[a] as u32 as f32, !held[b] as u32 as f32);
        let share = c / (wa + wb);
        acc[a].0 += share * wa;
        acc[a].1 += 1;
        acc[b].0 -= share * wb;
        acc[b].1 += 1;
    }
    for (p, (delta, n)) in x.iter_mut().zip(acc.iter()) {
        if *n > 0 {
            *p += *delta * (omega / *n as f32);
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sim = prepared(Method::Paper, 50, false, 1);
    let hanging = sim.positions().to_vec();
    for frame in 0..10 {
        sim.step(&force_input(20.0, frame));
    }
    let grid = sim.grid().clone();
    let pushed = sim.positions().to_vec();
    // The flat starting flag stretched by 25 % away from its top hoist corner: a state the pass
    // can resolve, unlike the pushed one (whose springs Kang's sagging step left far over).
    let rest = &grid.rest_positions;
    let origin = rest[0];
    let mut stretched: Vec<Vec3> = rest.iter().map(|p| origin + (*p - origin) * 1.25).collect();
    for &s in &grid.attached {
        // S stays on the pole, so the limit can be met.
        stretched[s as usize] = rest[s as usize];
    }
    let mut held = vec![false; hanging.len()];
    for &s in &grid.attached {
        held[s as usize] = true;
    }
    let weights: Vec<f32> = held.iter().map(|&h| if h { 0.0 } else { 1.0 }).collect();
    let exec = Exec::serial();

    type Run = Box<dyn Fn(&mut Vec<Vec3>, u32)>;
    let fast = |order: RowOrder| -> Run {
        let (grid, weights) = (grid.clone(), weights.clone());
        Box::new(move |x: &mut Vec<Vec3>, k: u32| {
            let mut p = Points::default();
            p.load(x);
            let mut scratch = ConstraintScratch::default();
            let (exec, params) = (Exec::serial(), drape::sim::Params::default());
            let ctx = StepContext::new(&exec, &grid, &params, 1.0 / 30.0, &weights);
            strain_limit_ordered(&ctx, &mut p, TAU_C, k, &mut scratch, order);
            *x = p.to_vec3();
        })
    };
    let jacobi = |omega: f32| -> Run {
        let (grid, held) = (grid.clone(), held.clone());
        Box::new(move |x: &mut Vec<Vec3>, k: u32| {
            let mut acc = Vec::new();
            for _ in 0..k {
                jacobi_sweep(&grid, x, &held, omega, &mut acc);
            }
        })
    };
    let reference_run: Run = {
        let (grid, held) = (grid.clone(), held.clone());
        Box::new(move |x: &mut Vec<Vec3>, k: u32| {
            reference::strain_limit(&grid, x, &held, TAU_C, k);
        })
    };
    let methods: Vec<(&str, Run, RGBColor)> = vec![
        (
            "reference (storage order)",
            reference_run,
            RGBColor(52, 101, 164),
        ),
        (
            "fast, banded rows (default)",
            fast(RowOrder::Banded),
            RGBColor(214, 69, 65),
        ),
        (
            "fast, red-black rows",
            fast(RowOrder::RedBlack),
            RGBColor(230, 145, 56),
        ),
        ("Jacobi, averaged", jacobi(1.0), RGBColor(115, 115, 115)),
        (
            "Jacobi, over-relaxed 1.5",
            jacobi(1.5),
            RGBColor(78, 154, 6),
        ),
    ];
    let _ = exec;

    let mut csv = String::from("scene,method,iterations,time_us,residual\n");
    let mut scenes = Vec::new();
    for (scene, start) in [("pushed", &pushed), ("stretched", &stretched)] {
        let mut curves = Vec::new();
        for (name, run, colour) in &methods {
            let mut times: Vec<f64> = (0..5)
                .map(|_| {
                    let mut x = start.clone();
                    let t = Instant::now();
                    run(&mut x, MAX_ITERATIONS);
                    t.elapsed().as_secs_f64() * 1e6 / f64::from(MAX_ITERATIONS)
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let per_sweep = times[2];
            let mut points = vec![(0u32, residual(&grid, start, &held))];
            for k in (1..=MAX_ITERATIONS).filter(|k| *k <= 20 || k % 10 == 0) {
                let mut x = start.clone();
                run(&mut x, k);
                points.push((k, residual(&grid, &x, &held)));
            }
            for &(k, r) in &points {
                csv += &format!(
                    "{scene},{name},{k},{:.2},{r:.6}\n",
                    f64::from(k) * per_sweep
                );
            }
            let at = |n: u32| points.iter().find(|p| p.0 == n).map_or(0.0, |p| p.1);
            println!(
                "{scene:<9} {name:<28} {per_sweep:>7.2} us/sweep  RMS excess after 10: {:.5}, 50: {:.5}, {MAX_ITERATIONS}: {:.5}",
                at(10),
                at(50),
                at(MAX_ITERATIONS)
            );
            curves.push((name.to_string(), *colour, per_sweep, points));
        }
        scenes.push((scene, curves));
    }
    std::fs::create_dir_all("docs")?;
    std::fs::write("docs/convergence.csv", csv)?;

    drape::bench::plot::register_bundled_font()?;
    let root = BitMapBackend::new("docs/convergence.png", (1200, 960)).into_drawing_area();
    root.fill(&WHITE)?;
    let rows = root.split_evenly((2, 2));
    for (k, area) in rows.iter().enumerate() {
        let (scene, curves) = &scenes[k / 2];
        let floor = curves
            .iter()
            .flat_map(|c| c.3.iter().map(|p| p.1))
            .fold(f64::MAX, f64::min)
            .max(1e-5)
            * 0.7;
        let per_time = k % 2 == 1;
        let y_max = curves
            .iter()
            .flat_map(|c| c.3.iter().map(|p| p.1))
            .fold(1e-3, f64::max);
        let x_max = if per_time {
            curves
                .iter()
                .map(|c| c.2 * f64::from(MAX_ITERATIONS))
                .fold(1.0, f64::max)
        } else {
            f64::from(MAX_ITERATIONS)
        };
        let title = format!(
            "{scene}: residual against {}",
            if per_time { "solver time" } else { "sweeps" }
        );
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((1.0..x_max).log_scale(), (floor..y_max * 1.5).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(if per_time {
                "time, µs (log)"
            } else {
                "sweeps (log)"
            })
            .y_desc("RMS strain past τc (log)")
            .label_style(("sans-serif", 13))
            .draw()?;
        for (name, colour, per_sweep, points) in curves {
            let series: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.0 > 0)
                .map(|&(k, r)| {
                    let x = if per_time {
                        f64::from(k) * per_sweep
                    } else {
                        f64::from(k)
                    };
                    (x, r.max(floor))
                })
                .collect();
            let c = *colour;
            chart
                .draw_series(LineSeries::new(series, c.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
    }
    root.present()?;
    println!("wrote docs/convergence.csv and docs/convergence.png");
    Ok(())
}
