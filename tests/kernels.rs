//! The data-parallel kernels against the plain reference implementation of each stage, and
//! determinism across thread counts.

use drape::sim::testing::smooth_angles;
use drape::sim::testing::stiffness_by_kind;
use drape::sim::testing::velocity_from_positions;
use drape::sim::testing::StepContext;
use drape::sim::testing::{add_external_forces, add_spring_forces, wind_at, ForceScratch};
use drape::sim::testing::{explicit_step, kang_step, KangScratch, Prescribed};
use drape::sim::testing::{resolve_contacts, PoleCapsule};
use drape::sim::testing::{strain_limit, ConstraintScratch, STRAIN_TOLERANCE};
use drape::sim::testing::{Exec, Points};
use drape::sim::ClothGrid;
use drape::sim::{reference, FrameInput, Grab, Params, PoleDrive, Simulation};
use glam::Vec3;

/// A deterministic pseudo-random value in [-1, 1) for point `i`, stream `s`.
fn noise(i: usize, s: usize) -> f32 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (s as u64 + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 29;
    z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 32;
    (z % 2_000_000) as f32 / 1_000_000.0 - 1.0
}

/// An `nx × ny` cloth, stretched and rippled, with random velocities, two held corners and one
/// held interior point.
struct Case {
    params: Params,
    grid: ClothGrid,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    held: Vec<bool>,
}

fn case(nx: usize, ny: usize) -> Case {
    let params = Params {
        nx,
        ny,
        k: 3.0,
        damping: 0.01,
        wind_speed: 5.0,
        ..Params::default()
    };
    let grid = ClothGrid::new(&params);
    let mut x: Vec<Vec3> = grid
        .rest_positions
        .iter()
        .enumerate()
        .map(|(i, r)| *r * 1.3 + Vec3::new(noise(i, 0), noise(i, 1), noise(i, 2)) * 0.2 * grid.cell)
        .collect();
    let v = (0..grid.len())
        .map(|i| Vec3::new(noise(i, 3), noise(i, 4), noise(i, 5)))
        .collect();
    let mut held = vec![false; grid.len()];
    for &s in &grid.attached {
        held[s as usize] = true;
    }
    held[nx * (ny / 2) + nx / 2] = true;
    // Held points where they rest, so the strain limit stays feasible between them.
    for (i, &h) in held.iter().enumerate() {
        if h {
            x[i] = grid.rest_positions[i];
        }
    }
    Case {
        params,
        grid,
        x,
        v,
        held,
    }
}

fn points(v: &[Vec3]) -> Points {
    let mut p = Points::default();
    p.load(v);
    p
}

fn weights(held: &[bool]) -> Vec<f32> {
    held.iter().map(|&h| if h { 0.0 } else { 1.0 }).collect()
}

/// Executors with one, two and three threads (three splits the rows unevenly).
fn executors(n: usize) -> Vec<Exec> {
    vec![Exec::serial(), Exec::for_mesh(2, n), Exec::for_mesh(3, n)]
}

const SIZES: [(usize, usize); 4] = [(13, 9), (2, 2), (40, 37), (12, 70)];

#[test]
fn forces_match_the_reference_bit_for_bit() {
    for (nx, ny) in SIZES {
        let c = case(nx, ny);
        let (h, m) = (1.0 / 90.0, c.params.mass / c.grid.len() as f32);
        let k = stiffness_by_kind(&c.params);
        let wind = wind_at(&c.params, 0.7);
        let mut expected = vec![Vec3::ZERO; c.grid.len()];
        let w = weights(&c.held);
        let serial = Exec::serial();
        let ctx = StepContext::new(&serial, &c.grid, &c.params, h, &w);
        assert_eq!(ctx.point_mass, m);
        reference::add_spring_forces(&c.grid, k, c.params.damping, &c.x, &c.v, &mut expected);
        reference::add_external_forces(&ctx, wind, &c.x, &c.v, &mut expected);
        for exec in executors(c.grid.len()) {
            let (x, v) = (points(&c.x), points(&c.v));
            let mut f = Points::zeros(c.grid.len());
            let mut scratch = ForceScratch::default();
            let ctx = StepContext { exec: &exec, ..ctx };
            add_spring_forces(&ctx, &x, &v, &mut f, &mut scratch);
            add_external_forces(&ctx, wind, &x, &v, &mut f, &mut scratch);
            assert_eq!(
                f.to_vec3(),
                expected,
                "{nx} x {ny}, {} threads",
                exec.threads()
            );
        }
    }
}

#[test]
fn integrators_match_the_reference_bit_for_bit() {
    for (nx, ny) in SIZES {
        let c = case(nx, ny);
        let (h, m) = (1.0 / 30.0, c.params.mass / c.grid.len() as f32);
        let k = stiffness_by_kind(&c.params);
        let forces: Vec<Vec3> = (0..c.grid.len())
            .map(|i| Vec3::new(noise(i, 6), noise(i, 7), noise(i, 8)) * 0.01)
            .collect();
        let prescribed = [Prescribed {
            point: c.grid.attached[0],
            velocity: Vec3::new(0.5, 0.0, -1.0),
        }];
        let (mut xk, mut vk) = (c.x.clone(), c.v.clone());
        let w = weights(&c.held);
        let serial = Exec::serial();
        let ctx = StepContext::new(&serial, &c.grid, &c.params, h, &w);
        assert_eq!((ctx.point_mass, ctx.stiffness()), (m, k));
        let mut reference_scratch = reference::KangScratch::default();
        reference::kang_step(
            &ctx,
            &forces,
            &prescribed,
            &mut xk,
            &mut vk,
            &mut reference_scratch,
        );
        let (mut xe, mut ve) = (c.x.clone(), c.v.clone());
        reference::explicit_step(m, h, &forces, &prescribed, &mut xe, &mut ve);
        for exec in executors(c.grid.len()) {
            let f = points(&forces);
            let (mut x, mut v) = (points(&c.x), points(&c.v));
            let mut scratch = KangScratch::default();
            // Twice with one scratch: the cached denominators must give the same result.
            for _ in 0..2 {
                x.load(&c.x);
                v.load(&c.v);
                let ctx = StepContext { exec: &exec, ..ctx };
                kang_step(&ctx, &f, &prescribed, &mut x, &mut v, &mut scratch);
                assert_eq!(
                    (x.to_vec3(), v.to_vec3()),
                    (xk.clone(), vk.clone()),
                    "Kang {nx} x {ny}"
                );
            }
            let (mut x, mut v) = (points(&c.x), points(&c.v));
            let ctx = StepContext { exec: &exec, ..ctx };
            explicit_step(&ctx, &f, &prescribed, &mut x, &mut v);
            assert_eq!(
                (x.to_vec3(), v.to_vec3()),
                (xe.clone(), ve.clone()),
                "explicit {nx} x {ny}"
            );
        }
    }
}

#[test]
fn smoothing_and_contacts_match_the_reference_bit_for_bit() {
    for (nx, ny) in SIZES {
        let c = case(nx, ny);
        let mut expected = c.x.clone();
        reference::smooth_angles(&c.grid, &mut expected, &c.held, 0.7, &mut Vec::new());
        // A pole through the middle of the cloth, and a ground that cuts its lower part.
        let mid = c.x[c.grid.len() / 2];
        let pole = PoleCapsule {
            foot: Vec3::new(mid.x, -1.0, mid.z),
            length: 10.0,
            radius: 2.5 * c.grid.cell,
        };
        let ground = c.x[c.grid.len() * 3 / 4].y;
        let mut contacted = c.x.clone();
        reference::resolve_contacts(&mut contacted, &c.v, &c.held, ground, &pole);
        let w = weights(&c.held);
        for exec in executors(c.grid.len()) {
            let mut x = points(&c.x);
            let ctx = StepContext::new(&exec, &c.grid, &c.params, c.params.time_step, &w);
            smooth_angles(&ctx, &mut x, 0.7, &mut Points::default());
            assert_eq!(x.to_vec3(), expected, "smoothing {nx} x {ny}");
        }
        let mut x = points(&c.x);
        let moved = resolve_contacts(&mut x, &points(&c.v), &weights(&c.held), ground, &pole);
        assert!(moved > 0, "the case touches the pole and the ground");
        assert_eq!(x.to_vec3(), contacted, "contacts {nx} x {ny}");
    }
}

#[test]
fn velocity_update_is_the_position_change_over_h() {
    let c = case(13, 9);
    let (x, x0) = (points(&c.x), points(&c.v));
    let w = weights(&c.held);
    let mut v = Points::zeros(c.grid.len());
    velocity_from_positions(
        v.all_mut(),
        x.slice(0..c.grid.len()),
        x0.slice(0..c.grid.len()),
        &w,
        30.0,
    );
    for i in 0..c.grid.len() {
        let expected = if c.held[i] {
            Vec3::ZERO
        } else {
            (c.x[i] - c.v[i]) * 30.0
        };
        assert_eq!(v.get(i), expected, "point {i}");
    }
}

/// The largest structural and shear strain over springs with a free end.
fn worst_strain(grid: &ClothGrid, x: &[Vec3], held: &[bool]) -> f32 {
    let s = &grid.springs;
    (0..s.constrained_len())
        .filter(|&i| !(held[s.a[i] as usize] && held[s.b[i] as usize]))
        .map(|i| x[s.a[i] as usize].distance(x[s.b[i] as usize]) / s.rest[i] - 1.0)
        .fold(0.0, f32::max)
}

#[test]
fn constraint_pass_meets_the_reference_criterion() {
    for (nx, ny) in SIZES {
        let c = case(nx, ny);
        let tau_c = 0.1;
        let limit = (1.0 + tau_c) * (1.0 + STRAIN_TOLERANCE) - 1.0;
        let mut reference_x = c.x.clone();
        let r = reference::strain_limit(&c.grid, &mut reference_x, &c.held, tau_c, 50_000);
        assert!(
            r.converged,
            "reference converged on {nx} x {ny} ({} iterations)",
            r.iterations
        );
        let mut results = Vec::new();
        for exec in executors(c.grid.len()) {
            let mut x = points(&c.x);
            let w = weights(&c.held);
            let ctx = StepContext::new(&exec, &c.grid, &c.params, 1.0 / 30.0, &w);
            let f = strain_limit(
                &ctx,
                &mut x,
                tau_c,
                50_000,
                &mut ConstraintScratch::default(),
            );
            assert!(f.converged, "fast pass converged on {nx} x {ny}");
            assert_eq!(f.sweeps, f.iterations + 1);
            let x = x.to_vec3();
            let worst = worst_strain(&c.grid, &x, &c.held);
            assert!(worst <= limit * (1.0 + 1e-5), "{nx} x {ny}: strain {worst}");
            for (i, &h) in c.held.iter().enumerate() {
                if h {
                    assert_eq!(x[i], c.x[i], "held point {i} stayed");
                }
            }
            // Coloured Gauss–Seidel converges at the reference's rate, give or take.
            assert!(
                f.iterations <= 2 * r.iterations + 2 && r.iterations <= 2 * f.iterations + 2,
                "{nx} x {ny}: {} iterations against the reference's {}",
                f.iterations,
                r.iterations
            );
            results.push(x);
        }
        assert!(
            results.windows(2).all(|w| w[0] == w[1]),
            "same bits on every thread count"
        );
        // The capped pass reports the same thing as the reference: not converged.
        let mut x = points(&c.x);
        let (w, serial) = (weights(&c.held), Exec::serial());
        let ctx = StepContext::new(&serial, &c.grid, &c.params, 1.0 / 30.0, &w);
        let capped = strain_limit(&ctx, &mut x, tau_c, 1, &mut ConstraintScratch::default());
        let mut y = c.x.clone();
        let capped_ref = reference::strain_limit(&c.grid, &mut y, &c.held, tau_c, 1);
        assert_eq!(
            (capped.iterations, capped.converged),
            (capped_ref.iterations, capped_ref.converged)
        );
    }
}

#[test]
fn frames_are_bit_identical_whatever_the_thread_count() {
    // 30 rows is one constraint band; 70 rows are three, which must give the same bits on one
    // thread as on several.
    for (method, ny) in [
        ("paper", 30),
        ("provot", 30),
        ("explicit", 30),
        ("paper", 70),
    ] {
        let run = |threads: u32| {
            let mut p = Params {
                nx: 37,
                ny,
                tethers: true,
                threads,
                ..Params::default()
            };
            p.set("method", method).unwrap();
            let mut sim = Simulation::new(p).unwrap();
            assert_eq!(sim.threads(), threads.max(1) as usize);
            for f in 0..25 {
                let x = 0.3 * (f as f32 * 0.5).sin();
                sim.step(&FrameInput {
                    pole: PoleDrive::Follow(Vec3::new(0.0, 0.1 * x, x)),
                    grab: (f > 10).then_some(Grab {
                        point: (ny * 37 - 1) as u32,
                        target: Vec3::new(1.2, 1.5, 0.3),
                    }),
                });
            }
            (sim.positions().to_vec(), sim.velocities().to_vec())
        };
        let one = run(1);
        for threads in [2, 3] {
            assert!(
                run(threads) == one,
                "{method}: {threads} threads differ from one"
            );
        }
    }
}

#[test]
fn transpose_puts_each_value_at_its_column_major_place() {
    use drape::sim::testing::transpose_plane;
    for (rows, cols) in [(1, 1), (8, 8), (13, 9), (50, 50), (9, 17), (16, 3), (3, 24)] {
        let from: Vec<f32> = (0..rows * cols).map(|k| k as f32).collect();
        let mut to = vec![-1.0; rows * cols];
        transpose_plane(&from, &mut to, rows, cols);
        for j in 0..rows {
            for i in 0..cols {
                assert_eq!(
                    to[i * rows + j],
                    from[j * cols + i],
                    "{rows} x {cols} at ({i}, {j})"
                );
            }
        }
    }
}

#[test]
fn extra_sweeps_run_only_while_a_spring_is_past_the_hold_strain() {
    use drape::sim::testing::{strain_limit_budget, Budget, RowOrder};
    let c = case(40, 37);
    let (w, serial) = (weights(&c.held), Exec::serial());
    let ctx = StepContext::new(&serial, &c.grid, &c.params, 1.0 / 30.0, &w);
    let run = |positions: &[Vec3], hold: f32, extra: u32| {
        let mut x = points(positions);
        let budget = Budget {
            iterations: 1,
            extra,
            hold,
        };
        let order = RowOrder::Outward;
        let r = strain_limit_budget(
            &ctx,
            &mut x,
            0.05,
            budget,
            &mut ConstraintScratch::default(),
            order,
        );
        (r, x.to_vec3())
    };
    // The case's cloth is stretched far past 10 %: the extra sweeps all run and hold it
    // tighter than one sweep does.
    let (one, x1) = run(&c.x, 0.1, 0);
    let (more, x4) = run(&c.x, 0.1, 3);
    assert_eq!(one.iterations, 1);
    assert_eq!(
        more.iterations, 4,
        "past the hold strain, every extra sweep runs"
    );
    assert_eq!(more.sweeps, 4, "no checking sweep with extra sweeps");
    assert!(!more.converged, "still past 10 % after four sweeps");
    let (s1, s4) = (
        worst_strain(&c.grid, &x1, &c.held),
        worst_strain(&c.grid, &x4, &c.held),
    );
    assert!(s4 < s1, "more sweeps, less strain: {s4} against {s1}");
    // Once that pass has left nothing past a hold of 100 %, the next pass stops after its
    // one sweep and reports it converged.
    let hold = worst_strain(&c.grid, &x4, &c.held) + 0.5;
    let (calm, _) = run(&x4, hold, 3);
    assert_eq!((calm.iterations, calm.sweeps), (1, 1));
    assert!(calm.converged);
}
