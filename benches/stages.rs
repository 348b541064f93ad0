//! Criterion benchmarks of each solver stage alone, the fast kernel beside the plain reference,
//! at 50 x 50 and 256 x 256, on one thread. The state is a hanging flag after the Figure 4
//! warm-up, so the constraint pass has real work.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use drape::bench::prepared;
use drape::sim::testing::smooth_angles;
use drape::sim::testing::stiffness_by_kind;
use drape::sim::testing::StepContext;
use drape::sim::testing::{add_external_forces, add_spring_forces, ForceScratch};
use drape::sim::testing::{kang_step, KangScratch};
use drape::sim::testing::{resolve_contacts, resolve_solid_contacts, PoleCapsule, SolidContact};
use drape::sim::testing::{resolve_self_collisions, CollisionScratch, SelfContact};
use drape::sim::testing::{strain_limit, ConstraintScratch};
use drape::sim::testing::{Exec, Points};
use drape::sim::testing::{Reach, Window};
use drape::sim::ClothGrid;
use drape::sim::{reference, Method, Params};
use glam::Vec3;
use std::hint::black_box;
use std::time::Duration;

struct State {
    params: Params,
    grid: ClothGrid,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    held: Vec<bool>,
    weights: Vec<f32>,
    pole: PoleCapsule,
}

fn state(n: usize) -> State {
    let sim = prepared(Method::Paper, n, false, 1);
    // Stretch the hanging flag by 20 %, so every constraint sweep corrects springs.
    let origin = sim.positions()[0];
    let x: Vec<Vec3> = sim
        .positions()
        .iter()
        .map(|p| origin + (*p - origin) * 1.2)
        .collect();
    let mut held = vec![false; x.len()];
    for &s in &sim.grid().attached {
        held[s as usize] = true;
    }
    State {
        params: sim.params().clone(),
        grid: sim.grid().clone(),
        weights: held.iter().map(|&h| if h { 0.0 } else { 1.0 }).collect(),
        x,
        v: sim.velocities().to_vec(),
        held,
        pole: sim.pole_capsule(),
    }
}

/// A `drape` flag of `n` x `n` points streaming in the default wind after a warm-up, and its
/// points' weights (0 where held).
fn hanging(n: usize) -> (Points, Vec<f32>) {
    let params = Params {
        nx: n,
        ny: n,
        threads: 1,
        ..Params::default()
    };
    let mut sim = drape::sim::Simulation::new(params).expect("valid parameters");
    for _ in 0..if n > 128 { 8 } else { 60 } {
        sim.step(&drape::sim::FrameInput::default());
    }
    (points(sim.positions()), held_weights(&sim))
}

/// The points' weights of `sim`'s cloth: 0 where held, 1 elsewhere.
fn held_weights(sim: &drape::sim::Simulation) -> Vec<f32> {
    let mut weights = vec![1.0; sim.grid().len()];
    for &s in &sim.grid().attached {
        weights[s as usize] = 0.0;
    }
    weights
}

/// A `drape` flag of `n` x `n` points hanging in still air against the solid pole after 1.5 s
/// (50 x 50 only: a 256 x 256 flag takes a minute of solver time to fall that far): its
/// positions pressed 2 mm further toward the pole's axis (what a sub-step's other stages
/// hand the contacts), the positions as they were, its weights, grid and pole.
fn against_pole(n: usize) -> (Points, Points, Vec<f32>, ClothGrid, PoleCapsule) {
    let params = Params {
        nx: n,
        ny: n,
        threads: 1,
        wind_speed: 0.0,
        solid_pole: true,
        ..Params::default()
    };
    let mut sim = drape::sim::Simulation::new(params).expect("valid parameters");
    for _ in 0..90 {
        sim.step(&drape::sim::FrameInput::default());
    }
    let pole = sim.pole_capsule();
    let pressed: Vec<Vec3> = sim
        .positions()
        .iter()
        .map(|&p| {
            let out = Vec3::new(p.x - pole.foot.x, 0.0, p.z - pole.foot.z);
            p - out.normalize_or_zero() * 0.002
        })
        .collect();
    let grid = sim.grid().clone();
    (
        points(&pressed),
        points(sim.positions()),
        held_weights(&sim),
        grid,
        pole,
    )
}

fn points(v: &[Vec3]) -> Points {
    let mut p = Points::default();
    p.load(v);
    p
}

fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("stage");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    let exec = Exec::serial();
    for n in [50, 256] {
        let s = state(n);
        let ctx = StepContext::new(&exec, &s.grid, &s.params, s.params.time_step, &s.weights);
        let k = stiffness_by_kind(&s.params);
        let (x, v) = (points(&s.x), points(&s.v));
        let wind = Vec3::new(6.0, 0.0, -1.0);

        g.bench_function(BenchmarkId::new("forces/fast", n), |b| {
            let mut f = Points::zeros(s.grid.len());
            let mut scratch = ForceScratch::default();
            b.iter(|| {
                f.fill_zero();
                add_spring_forces(&ctx, &x, &v, &mut f, &mut scratch);
                add_external_forces(&ctx, wind, &x, &v, &mut f, &mut scratch);
                black_box(&f);
            })
        });
        g.bench_function(BenchmarkId::new("forces/reference", n), |b| {
            let mut f = vec![Vec3::ZERO; s.grid.len()];
            b.iter(|| {
                f.fill(Vec3::ZERO);
                reference::add_spring_forces(&s.grid, k, s.params.damping, &s.x, &s.v, &mut f);
                reference::add_external_forces(&ctx, wind, &s.x, &s.v, &mut f);
                black_box(&f);
            })
        });

        let forces = points(&vec![Vec3::new(0.0, -0.001, 0.0); s.grid.len()]);
        let forces_v = forces.to_vec3();
        g.bench_function(BenchmarkId::new("kang/fast", n), |b| {
            let mut scratch = KangScratch::default();
            let (mut xx, mut vv) = (x.clone(), v.clone());
            b.iter(|| {
                kang_step(&ctx, &forces, &[], &mut xx, &mut vv, &mut scratch);
                black_box(&xx);
            })
        });
        g.bench_function(BenchmarkId::new("kang/reference", n), |b| {
            let mut scratch = reference::KangScratch::default();
            let (mut xx, mut vv) = (s.x.clone(), s.v.clone());
            b.iter(|| {
                reference::kang_step(&ctx, &forces_v, &[], &mut xx, &mut vv, &mut scratch);
                black_box(&xx);
            })
        });

        // Ten sweeps from the same stretched state each time (the paper's cap).
        g.bench_function(BenchmarkId::new("constraints10/fast", n), |b| {
            let mut scratch = ConstraintScratch::default();
            b.iter_batched_ref(
                || x.clone(),
                |xx| black_box(strain_limit(&ctx, xx, s.params.tau_c, 10, &mut scratch)),
                BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("constraints10/reference", n), |b| {
            b.iter_batched_ref(
                || s.x.clone(),
                |xx| {
                    black_box(reference::strain_limit(
                        &s.grid,
                        xx,
                        &s.held,
                        s.params.tau_c,
                        10,
                    ))
                },
                BatchSize::SmallInput,
            )
        });

        g.bench_function(BenchmarkId::new("smoothing/fast", n), |b| {
            let mut scratch = Points::default();
            b.iter_batched_ref(
                || x.clone(),
                |xx| smooth_angles(&ctx, xx, 0.9, &mut scratch),
                BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("smoothing/reference", n), |b| {
            let mut scratch = Vec::new();
            b.iter_batched_ref(
                || s.x.clone(),
                |xx| reference::smooth_angles(&s.grid, xx, &s.held, 0.9, &mut scratch),
                BatchSize::SmallInput,
            )
        });

        g.bench_function(BenchmarkId::new("contacts/fast", n), |b| {
            b.iter_batched_ref(
                || x.clone(),
                |xx| black_box(resolve_contacts(xx, &x, &s.weights, 0.0, &s.pole)),
                BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("contacts/reference", n), |b| {
            b.iter_batched_ref(
                || s.x.clone(),
                |xx| black_box(reference::resolve_contacts(xx, &s.x, &s.held, 0.0, &s.pole)),
                BatchSize::SmallInput,
            )
        });

        // The solid pole's contacts, points and swept edges, on a flag hanging against it.
        if n == 50 {
            let (pressed, start, held, grid, pole) = against_pole(n);
            let solid = SolidContact {
                ground_friction: 0.3,
                pole_friction: 0.3,
                pole_shift: Vec3::ZERO,
                edge_reach: pole.radius + 3.0 * grid.cell,
            };
            g.bench_function(BenchmarkId::new("solid_contacts", n), |b| {
                b.iter_batched_ref(
                    || pressed.clone(),
                    |xx| {
                        black_box(resolve_solid_contacts(
                            xx,
                            &start,
                            &held,
                            &grid.edges,
                            0.0,
                            &pole,
                            solid,
                        ))
                    },
                    BatchSize::SmallInput,
                )
            });
        }

        // Self-collision on a drape flag streaming in the wind, which touches nothing (the
        // stretched paper flag above is crumpled into hundreds of contacts): with the broad
        // phase kept from the last sub-step (no point moved), and made anew.
        let (x, weights) = hanging(n);
        // Half a cell, as the default is at 50 x 50.
        let contact = SelfContact {
            thickness: drape::sim::params::DEFAULT_THICKNESS * 49.0 / (n - 1) as f32,
            friction: 0.3,
            yielding: None,
        };
        let hung = StepContext::new(&exec, &s.grid, &s.params, s.params.time_step, &weights);
        let mut kept = CollisionScratch::default();
        g.bench_function(BenchmarkId::new("self_collision/kept", n), |b| {
            b.iter_batched_ref(
                || (x.clone(), x.clone()),
                |(xx, x0)| black_box(resolve_self_collisions(&hung, xx, x0, contact, &mut kept)),
                BatchSize::SmallInput,
            )
        });
        // The flag shifted by half the thickness one way and back, call by call: more than
        // the kept broad phase allows, so each call makes it anew in warm buffers.
        let mut shifted = [x.clone(), x.clone()];
        for v in &mut shifted[1].z {
            *v += 0.5 * contact.thickness;
        }
        let (mut rebuilt, mut turn) = (CollisionScratch::default(), 0);
        g.bench_function(BenchmarkId::new("self_collision/rebuilt", n), |b| {
            b.iter_batched_ref(
                || {
                    turn ^= 1;
                    (shifted[turn].clone(), shifted[turn].clone())
                },
                |(xx, x0)| {
                    black_box(resolve_self_collisions(
                        &hung,
                        xx,
                        x0,
                        contact,
                        &mut rebuilt,
                    ))
                },
                BatchSize::SmallInput,
            )
        });

        // Contact's motion bounds rebuilt on the flag streaming in the wind (50 x 50 only: at
        // 256 x 256 one rebuild takes longer than the group's time).
        if n == 50 {
            let reach = Reach {
                query: 0.7 * s.grid.cell,
            };
            let mut window = Window::default();
            g.bench_function(BenchmarkId::new("bounds/rebuild", n), |b| {
                b.iter(|| {
                    window.rebuild(&s.grid, &x, &s.pole, &s.grid.attached, reach);
                    black_box(window.bounds()[0])
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
