//! What forces the `drape` preset's sub-steps to grow with the mesh: at 50, 128 and 256 points
//! across, with the sub-steps held at 12, the share of springs over τc and the worst strain
//! against the sweeps of Provot's pass after each Kang step (1 to 64), the strain Kang's step
//! leaves for the pass, and the Kang step's cost in sweeps, without and with the coarse levels;
//! then how fast one sweep removes a smooth stretch at each size. Writes `docs/scale_sweeps.csv` and `docs/scale_sweeps.png`.
//! `cargo run --release --example scale_sweeps -- [threads] [sizes...]`.

use drape::bench::prepared;
use drape::sim::testing::StepContext;
use drape::sim::testing::{strain_limit_ordered, ConstraintScratch, Exec, Points, RowOrder};
use drape::sim::{FrameInput, Method, Params, Simulation};
use plotters::prelude::*;
use std::fmt::Write as _;

const SWEEPS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];
const SUBSTEPS: u32 = 12;
const FRAMES: u32 = 60;
const FROM: u32 = 31;
const WINDS: [f32; 2] = [6.0, 20.0];

struct Row {
    levels: bool,
    n: usize,
    wind: f32,
    sweeps: u32,
    over: f64,
    max_strain: f32,
    used: f64,
    pre_pass: f32,
    kang_sweeps: f64,
    ms: f64,
}

/// The `drape` preset at `n` points across with `SUBSTEPS` sub-steps and `sweeps` passes a
/// sub-step, the bending kept the material's (what mesh scaling would give it).
fn params(n: usize, wind: f32, sweeps: u32, levels: bool, threads: u32) -> Params {
    let mut p = Params::preset(Method::Drape);
    p.nx = n;
    p.ny = n;
    p.threads = threads;
    let d = p.cell_size();
    let bend = p.bend_stiffness();
    p.mesh_scaling = false;
    p.bend_fraction = bend / p.k;
    assert!((p.bend_stiffness() - bend).abs() <= 1e-6 * bend, "{d}");
    p.effort_follows_load = false;
    p.substeps = SUBSTEPS;
    p.max_iterations = sweeps;
    p.extra_iterations = 0;
    p.wind_speed = wind;
    p.wind_gust = 0.3;
    p.wind_direction = -20.0;
    p.coarse_levels = levels;
    p
}

fn run(n: usize, wind: f32, sweeps: u32, levels: bool, threads: u32) -> Row {
    let mut sim = Simulation::new(params(n, wind, sweeps, levels, threads)).expect("valid");
    sim.set_stage_timing(true);
    sim.set_pre_pass_strain(true);
    let (mut over, mut max_strain, mut used, mut pre_pass) = (0.0, 0.0f32, 0.0, 0.0f32);
    let (mut kang, mut pass, mut pass_sweeps, mut ms) = (0.0, 0.0, 0u64, 0.0);
    for frame in 1..=FRAMES {
        let r = sim.step(&FrameInput::default());
        if frame < FROM {
            continue;
        }
        let m = sim.strain_metrics();
        over += f64::from(m.superelastic_fraction);
        max_strain = max_strain.max(m.max_strain);
        used += f64::from(r.constraint_iterations) / f64::from(r.substeps);
        pre_pass = pre_pass.max(r.pre_pass_strain);
        kang += r.times.integration;
        pass += r.times.constraints;
        pass_sweeps += u64::from(r.constraint_sweeps);
        ms += r.times.total() * 1e3;
    }
    let count = f64::from(FRAMES - FROM + 1);
    Row {
        levels,
        n,
        wind,
        sweeps,
        over: over / count,
        max_strain,
        used: used / count,
        pre_pass,
        kang_sweeps: kang / (pass / pass_sweeps.max(1) as f64) / (count * f64::from(SUBSTEPS)),
        ms: ms / count,
    }
}

/// RMS of the strain past 0.1 over the constrained springs with a free end.
fn residual(sim: &Simulation, x: &Points, held: &[f32]) -> f64 {
    let g = sim.grid();
    let s = &g.springs;
    let (mut sum, mut count) = (0.0f64, 0usize);
    for i in 0..s.constrained_len() {
        let (a, b) = (s.a[i] as usize, s.b[i] as usize);
        if held[a] == 0.0 && held[b] == 0.0 {
            continue;
        }
        let strain = x.get(a).distance(x.get(b)) / s.rest[i] - 1.0;
        sum += f64::from((strain - 0.1).max(0.0)).powi(2);
        count += 1;
    }
    (sum / count.max(1) as f64).sqrt()
}

/// The residual after each of 64 sweeps from the flag hanging at rest stretched 25 % from the
/// pole (a smooth, whole-flag error).
fn contraction(n: usize, threads: u32) -> Vec<f64> {
    let sim = prepared(Method::Paper, n, false, threads);
    let origin = sim.positions()[0];
    let stretched: Vec<_> = sim
        .positions()
        .iter()
        .map(|p| origin + (*p - origin) * 1.25)
        .collect();
    let mut w = vec![1.0f32; stretched.len()];
    for &s in &sim.grid().attached {
        w[s as usize] = 0.0;
    }
    let exec = Exec::for_mesh(threads, stretched.len());
    let mut x = Points::default();
    x.load(&stretched);
    let mut scratch = ConstraintScratch::default();
    let mut out = vec![residual(&sim, &x, &w)];
    for _ in 0..64 {
        let ctx = StepContext::new(&exec, sim.grid(), sim.params(), 1.0 / 30.0, &w);
        strain_limit_ordered(&ctx, &mut x, 0.1, 1, &mut scratch, RowOrder::Outward);
        out.push(residual(&sim, &x, &w));
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let threads: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let sizes: Vec<usize> = match args.get(2..) {
        Some(rest) if !rest.is_empty() => rest.iter().filter_map(|s| s.parse().ok()).collect(),
        _ => vec![50, 128, 256],
    };
    let mut csv = String::from(
        "levels,n,wind,sweeps_cap,over_tau,max_strain,sweeps_used,pre_pass_strain,kang_in_sweeps,ms\n",
    );
    let mut rows = Vec::new();
    for (levels, &n) in [false, true]
        .into_iter()
        .flat_map(|l| sizes.iter().map(move |n| (l, n)))
    {
        for wind in WINDS {
            for sweeps in SWEEPS {
                let r = run(n, wind, sweeps, levels, threads);
                eprintln!(
                    "levels {} n {} wind {} cap {:2}: over {:.2} % max {:.3} used {:.1} pre {:.3} K {:.2} {:.1} ms",
                    r.levels, r.n, r.wind, r.sweeps, 100.0 * r.over, r.max_strain, r.used, r.pre_pass,
                    r.kang_sweeps, r.ms
                );
                writeln!(
                    csv,
                    "{},{},{},{},{:.5},{:.4},{:.2},{:.4},{:.2},{:.2}",
                    r.levels,
                    r.n,
                    r.wind,
                    r.sweeps,
                    r.over,
                    r.max_strain,
                    r.used,
                    r.pre_pass,
                    r.kang_sweeps,
                    r.ms
                )?;
                rows.push(r);
            }
        }
    }
    csv.push_str("\nn,sweep,residual\n");
    let mut curves = Vec::new();
    for &n in &sizes {
        let c = contraction(n, threads);
        for (k, r) in c.iter().enumerate() {
            writeln!(csv, "{n},{k},{r:.6e}")?;
        }
        let rho = (c[64] / c[16]).powf(1.0 / 48.0);
        eprintln!(
            "n {n}: residual {:.3e} -> {:.3e} after 64 sweeps; rho {rho:.4}",
            c[0], c[64]
        );
        curves.push((n, c));
    }
    std::fs::write("docs/scale_sweeps.csv", csv)?;
    plot(&rows, &sizes)?;
    Ok(())
}

fn plot(rows: &[Row], sizes: &[usize]) -> Result<(), Box<dyn std::error::Error>> {
    drape::bench::plot::register_bundled_font()?;
    let root = BitMapBackend::new("docs/scale_sweeps.png", (1000, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 2));
    let cases = [false, true]
        .into_iter()
        .flat_map(|l| WINDS.map(|w| (l, w)));
    for (panel, (levels, wind)) in panels.iter().zip(cases) {
        let with = if levels { ", coarse levels" } else { "" };
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("hang at {wind} m/s, {SUBSTEPS} sub-steps{with}"),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d((1u32..64u32).log_scale(), (0.05f32..1.0f32).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("sweeps a sub-step (cap)")
            .y_desc("max strain")
            .draw()?;
        for (k, &n) in sizes.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let points: Vec<_> = rows
                .iter()
                .filter(|r| r.n == n && r.wind == wind && r.levels == levels)
                .map(|r| (r.sweeps, r.max_strain.clamp(0.05, 1.0)))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("{n} x {n}"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        chart
            .draw_series(LineSeries::new([(1, 0.15f32), (64, 0.15)], BLACK.mix(0.4)))?
            .label("target 0.15");
        chart.configure_series_labels().border_style(BLACK).draw()?;
    }
    root.present()?;
    Ok(())
}
