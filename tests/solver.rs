//! Behaviour of the solver's stages and of whole frames.

use drape::bench::distribution_iterations;
use drape::sim::testing::smooth_angles;
use drape::sim::testing::zigzag_score;
use drape::sim::testing::StepContext;
use drape::sim::testing::{distribute_force, DrivenForce};
use drape::sim::testing::{kang_step, KangScratch};
use drape::sim::testing::{strain_limit, ConstraintScratch, STRAIN_TOLERANCE};
use drape::sim::testing::{Exec, Points};
use drape::sim::*;
use drape::sim::{ClothGrid, Springs};
use glam::Vec3;

fn points(v: &[Vec3]) -> Points {
    let mut p = Points::default();
    p.load(v);
    p
}

fn weights(held: &[bool]) -> Vec<f32> {
    held.iter().map(|&h| if h { 0.0 } else { 1.0 }).collect()
}

/// The fast constraint pass on `Vec3` positions, on one thread.
fn project(
    grid: &ClothGrid,
    x: &mut Vec<Vec3>,
    held: &[bool],
    tau_c: f32,
    cap: u32,
) -> drape::sim::testing::ConstraintReport {
    let mut p = points(x);
    let (params, w, exec) = (Params::default(), weights(held), Exec::serial());
    let ctx = StepContext::new(&exec, grid, &params, 1.0 / 30.0, &w);
    let r = strain_limit(&ctx, &mut p, tau_c, cap, &mut ConstraintScratch::default());
    *x = p.to_vec3();
    r
}

/// The fast smoothing on `Vec3` positions, on one thread.
fn smooth(grid: &ClothGrid, x: &mut Vec<Vec3>, held: &[bool], alpha: f32) {
    let mut p = points(x);
    let (params, w, exec) = (Params::default(), weights(held), Exec::serial());
    let ctx = StepContext::new(&exec, grid, &params, params.time_step, &w);
    smooth_angles(&ctx, &mut p, alpha, &mut Points::default());
    *x = p.to_vec3();
}

fn still_params(n: usize) -> Params {
    Params {
        nx: n,
        ny: n,
        wind_speed: 0.0,
        ..Params::default()
    }
}

fn wave_input(frame: usize) -> FrameInput {
    let x = 0.3 * ((frame as f32) * 0.4).sin();
    FrameInput {
        pole: PoleDrive::Follow(Vec3::new(0.0, 0.0, x)),
        grab: None,
    }
}

#[test]
fn hanging_flag_settles_with_strain_within_tau_c() {
    let mut p = still_params(20);
    p.apply_method(Method::Provot);
    p.pole_radius = 0.001;
    let mut sim = Simulation::new(p.clone()).unwrap();
    let start = sim.metrics();
    let mut reports = Vec::new();
    for _ in 0..900 {
        reports.push(sim.step(&FrameInput::default()));
    }
    let end = sim.metrics();
    assert!(
        end.total_energy() < start.total_energy(),
        "energy fell: {} -> {}",
        start.total_energy(),
        end.total_energy()
    );
    assert!(
        end.kinetic_energy < 1.0e-5,
        "at rest: KE = {}",
        end.kinetic_energy
    );
    assert!(
        reports.last().unwrap().converged,
        "constraint pass converged"
    );
    // Strain away from the pole: where the limp cloth wraps the pole a spring may cross it,
    // which no projection can resolve (see README, "What we measured").
    let g = sim.grid();
    let x = sim.positions();
    let axis_distance = |v: Vec3| Vec3::new(v.x, 0.0, v.z).length();
    let mut worst = 0.0f32;
    for s in 0..g.springs.structural_end {
        let (a, b) = (x[g.springs.a[s] as usize], x[g.springs.b[s] as usize]);
        if axis_distance(a) > 0.05 && axis_distance(b) > 0.05 {
            worst = worst.max(a.distance(b) / g.springs.rest[s] - 1.0);
        }
    }
    assert!(
        worst <= p.tau_c * (1.0 + STRAIN_TOLERANCE) + STRAIN_TOLERANCE,
        "max strain away from the pole {worst} <= tau_c {}",
        p.tau_c
    );
}

#[test]
fn distribution_conserves_total_force_and_off_keeps_it_on_s() {
    let n = 100;
    let m = 0.01;
    let driven = [
        DrivenForce {
            point: 0,
            force: Vec3::new(3.0, -1.0, 2.0),
        },
        DrivenForce {
            point: 90,
            force: Vec3::new(0.5, 4.0, -2.5),
        },
        DrivenForce {
            point: 7,
            force: Vec3::new(0.001, 0.0, 0.0),
        },
    ];
    let total: Vec3 = driven.iter().map(|d| d.force).sum();

    let mut on_points = Points::zeros(n);
    let dist = distribute_force(&mut on_points, m, &driven, 5.0, true);
    let on = on_points.to_vec3();
    let sum_on: Vec3 = on.iter().copied().sum();
    assert!((sum_on - total).length() < 1.0e-5, "{sum_on} vs {total}");
    assert!(dist.acceleration.length() > 0.0);
    // The strong forces keep exactly m·μ locally (plus their share); the weak one all of it.
    let local0 = on[0] - dist.acceleration * m;
    assert!((local0.length() - m * 5.0).abs() < 1.0e-5);
    assert!((on[7] - dist.acceleration * m - driven[2].force).length() < 1.0e-6);
    // An untouched point received exactly its share.
    assert_eq!(on[50], dist.acceleration * m);

    let mut off_points = Points::zeros(n);
    let dist = distribute_force(&mut off_points, m, &driven, 5.0, false);
    let off = off_points.to_vec3();
    assert_eq!(dist.acceleration, Vec3::ZERO);
    for d in &driven {
        assert_eq!(off[d.point as usize], d.force);
    }
    assert_eq!(off[50], Vec3::ZERO);
}

/// A grid of two points and one spring, built by hand.
fn two_point_grid(rest: f32) -> ClothGrid {
    ClothGrid {
        nx: 2,
        ny: 1,
        cell: rest,
        springs: Springs {
            a: vec![0],
            b: vec![1],
            rest: vec![rest],
            structural_end: 1,
            shear_end: 1,
        },
        triangles: vec![],
        uvs: vec![glam::Vec2::ZERO; 2],
        rest_positions: vec![Vec3::ZERO, Vec3::X * rest],
        attached: vec![],
        spring_counts: vec![[1, 0, 0], [1, 0, 0]],
        tethers: vec![],
        tether_passes: vec![],
        edges: vec![],
    }
}

#[test]
fn kang_step_matches_hand_computation_on_two_points() {
    let (k, c, m, h, rest) = (40.0f64, 0.3f64, 0.5f64, 1.0f64 / 30.0, 1.0f32);
    let grid = two_point_grid(rest);
    let mut x = vec![Vec3::ZERO, Vec3::new(1.5, 0.0, 0.0)];
    let mut v = vec![Vec3::new(0.0, 1.0, 0.0), Vec3::new(-0.2, 0.0, 0.0)];
    // Spring force on point 0 toward point 1: k (len − l0) plus damping along the spring.
    let rel = (v[1] - v[0]).x as f64;
    let f0 = k * 0.5 + c * rel;
    let forces = vec![
        Vec3::new(f0 as f32, 0.0, 0.0),
        Vec3::new(-f0 as f32, 0.0, 0.0),
    ];
    let denom = m + h * c + h * h * k;
    let w = h * c + h * h * k;
    let star = [f0 * h / denom, -f0 * h / denom];
    let dv0 = (f0 * h + w * star[1]) / denom;
    let dv1 = (-f0 * h + w * star[0]) / denom;
    let expected_v = [v[0].x as f64 + dv0, v[1].x as f64 + dv1];
    let expected_x = [h * expected_v[0], 1.5 + h * expected_v[1]];

    // The plain reference and the fast kernel both match the hand computation.
    // Only structural springs: the stiffness is k, the damping c.
    let params = Params {
        k: k as f32,
        damping: c as f32,
        ..Params::default()
    };
    let exec = Exec::serial();
    let ctx = StepContext {
        point_mass: m as f32,
        ..StepContext::new(&exec, &grid, &params, h as f32, &[1.0, 1.0])
    };
    let (mut xr, mut vr) = (x.clone(), v.clone());
    let mut reference_scratch = drape::sim::reference::KangScratch::default();
    drape::sim::reference::kang_step(&ctx, &forces, &[], &mut xr, &mut vr, &mut reference_scratch);
    let (mut xp, mut vp) = (points(&x), points(&v));
    let forces = points(&forces);
    kang_step(
        &ctx,
        &forces,
        &[],
        &mut xp,
        &mut vp,
        &mut KangScratch::default(),
    );
    assert_eq!((xp.to_vec3(), vp.to_vec3()), (xr, vr), "fast = reference");
    x = xp.to_vec3();
    v = vp.to_vec3();
    for i in 0..2 {
        assert!(
            (v[i].x as f64 - expected_v[i]).abs() < 1e-5,
            "v{i}: {} vs {}",
            v[i].x,
            expected_v[i]
        );
        assert!(
            (x[i].x as f64 - expected_x[i]).abs() < 1e-5,
            "x{i}: {} vs {}",
            x[i].x,
            expected_x[i]
        );
    }
    // The y velocity of point 0 is untouched by an x-only force.
    assert_eq!(v[0].y, 1.0);
}

#[test]
fn kang_is_stable_where_explicit_euler_blows_up() {
    let run = |integrator: Integrator| {
        let mut p = still_params(12);
        p.k = 50.0;
        p.integrator = integrator;
        p.constraints = false;
        p.smoothing = false;
        p.distribution = false;
        let mut sim = Simulation::new(p).unwrap();
        let mut worst = 0.0f32;
        for f in 0..120 {
            sim.step(&wave_input(f));
            worst = worst.max(
                sim.positions()
                    .iter()
                    .map(|x| x.length())
                    .fold(0.0, f32::max),
            );
        }
        (sim.recoveries(), worst)
    };
    let (kang_recoveries, kang_extent) = run(Integrator::Kang);
    let (explicit_recoveries, explicit_extent) = run(Integrator::Explicit);
    assert_eq!(kang_recoveries, 0, "Kang never blew up");
    assert!(
        kang_extent < 5.0,
        "Kang stayed near the pole: {kang_extent}"
    );
    assert!(
        explicit_recoveries > 0 || explicit_extent > 100.0,
        "explicit Euler blew up at the same h: recoveries {explicit_recoveries}, extent {explicit_extent}"
    );
}

#[test]
fn constraint_pass_converges_and_never_moves_held_points() {
    let p = still_params(16);
    let sim = Simulation::new(p.clone()).unwrap();
    let grid = sim.grid();
    // Stretch the cloth 1.6x away from its top-left corner, with a deterministic ripple.
    let mut x: Vec<Vec3> = grid
        .rest_positions
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let o = grid.rest_positions[0];
            o + (*r - o) * 1.6 + Vec3::new(0.0, 0.0, 0.01 * ((i * 7 % 11) as f32))
        })
        .collect();
    // Hold the top hoist corner (stretching from it keeps the target feasible) and one more
    // point, whose constraint then has a held end on each side.
    let anchors = [0u32, 5];
    let mut held = vec![false; x.len()];
    for &s in &anchors {
        held[s as usize] = true;
    }
    x[5] = x[0] + (x[5] - x[0]) * (1.05 / 1.6);
    let before: Vec<Vec3> = anchors.iter().map(|&s| x[s as usize]).collect();
    let report = project(grid, &mut x, &held, p.tau_c, 20_000);
    assert!(
        report.converged,
        "converged in {} iterations",
        report.iterations
    );
    assert!(report.iterations > 1);
    let limit = (1.0 + p.tau_c) * (1.0 + STRAIN_TOLERANCE);
    for s in 0..grid.springs.constrained_len() {
        let (a, b) = (grid.springs.a[s] as usize, grid.springs.b[s] as usize);
        let len = x[a].distance(x[b]);
        assert!(
            len <= limit * grid.springs.rest[s] * (1.0 + 1e-5),
            "spring {s} at {len}"
        );
    }
    for (&s, b) in anchors.iter().zip(before) {
        assert_eq!(x[s as usize], b, "held point {s} did not move");
    }
    // A capped pass reports that it did not converge.
    let mut y: Vec<Vec3> = grid.rest_positions.iter().map(|r| *r * 1.6).collect();
    let capped = project(grid, &mut y, &held, p.tau_c, 2);
    assert_eq!(capped.iterations, 2);
    assert!(!capped.converged);
}

fn zigzag_grid(n: usize) -> (ClothGrid, Vec<Vec3>) {
    let sim = Simulation::new(still_params(n)).unwrap();
    let grid = sim.grid().clone();
    let x = grid
        .rest_positions
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let (col, row) = (i % n, i / n);
            Vec3::new(r.x, r.y, if (col + row) % 2 == 0 { 0.01 } else { -0.01 })
        })
        .collect();
    (grid, x)
}

#[test]
fn smoothing_identity_at_alpha_one_and_reduces_zigzag() {
    let (grid, x) = zigzag_grid(12);
    let held = vec![false; x.len()];

    let mut same = x.clone();
    smooth(&grid, &mut same, &held, 1.0);
    assert_eq!(same, x, "alpha = 1 leaves the cloth untouched");

    let mut smoothed = x.clone();
    smooth(&grid, &mut smoothed, &held, 0.5);
    let (before, after) = (zigzag_score(&grid, &x), zigzag_score(&grid, &smoothed));
    assert!(after < 0.5 * before, "zigzag {before} -> {after}");
}

#[test]
fn smoothing_a_3_by_3_sheet_matches_a_hand_computation() {
    // A flat 3 x 3 sheet at z = 0, points (i, −j); p = 3j + i. Lifted: the corner 0
    // (z 0.3), the top edge's middle 1 (z 0.4) and the centre 4 (z 1); the bottom middle 7
    // (z 0.8) is held. α = 0.5, every new position from the old ones (eq. 7):
    // - corners and held points stay;
    // - 1 (a row edge): mid of 0 and 2 = (1, 0, 0.15) → (1, 0, 0.275);
    // - 3 (a column edge): mid of 0 and 6 = (0, −1, 0.15) → (0, −1, 0.075);
    // - 5: mid of 2 and 8 = (2, −1, 0) → stays;
    // - 4: mean of 3, 5, 1 and 7 as they were = (1, −1, 0.3) → (1, −1, 0.65); with 1 as
    //   already smoothed it would be 0.634375, so the copy matters.
    let grid = ClothGrid::new(&Params {
        nx: 3,
        ny: 3,
        width: 2.0,
        ..Params::default()
    });
    let lifted = [(0, 0.3), (1, 0.4), (4, 1.0), (7, 0.8)];
    let mut x: Vec<Vec3> = (0..9)
        .map(|p| Vec3::new((p % 3) as f32, -((p / 3) as f32), 0.0))
        .collect();
    for (p, z) in lifted {
        x[p].z = z;
    }
    let mut held = vec![false; 9];
    held[7] = true;
    let before = x.clone();
    smooth(&grid, &mut x, &held, 0.5);
    let expected_z = [0.3, 0.275, 0.0, 0.075, 0.65, 0.0, 0.0, 0.8, 0.0];
    for p in 0..9 {
        assert_eq!(
            x[p].truncate(),
            before[p].truncate(),
            "point {p} stays in its plane"
        );
        assert!(
            (x[p].z - expected_z[p]).abs() < 1e-6,
            "point {p}: z {} against {}",
            x[p].z,
            expected_z[p]
        );
    }
    assert_eq!(x[0], before[0], "a corner stays exactly");
    assert_eq!(x[7], before[7], "a held point stays exactly");
}

#[test]
fn two_runs_are_bit_identical() {
    let run = || {
        let mut sim = Simulation::new(Params::default()).unwrap();
        for f in 0..90 {
            let mut input = wave_input(f);
            if (30..50).contains(&f) {
                input.grab = Some(Grab {
                    point: 600,
                    target: Vec3::new(0.6, 1.2, 0.4),
                });
            }
            sim.step(&input);
        }
        (
            sim.positions().to_vec(),
            sim.velocities().to_vec(),
            sim.pole(),
        )
    };
    let (a, b) = (run(), run());
    assert!(a
        .0
        .iter()
        .zip(&b.0)
        .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits)));
    assert!(a
        .1
        .iter()
        .zip(&b.1)
        .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits)));
    assert_eq!(a.2, b.2);
}

#[test]
fn bad_parameters_are_rejected_naming_field_and_range() {
    let cases = [
        ("nx", "1"),
        ("ny", "513"),
        ("k", "-1"),
        ("alpha", "1.5"),
        ("alpha", "NaN"),
        ("mu", "-0.1"),
        ("tau_c", "0"),
        ("time_step", "0"),
        ("time_step", "-0.01"),
        ("mass", "inf"),
        ("substeps", "0"),
        ("max_iterations", "0"),
        ("width", "100"),
        ("gravity", "-9.8"),
        ("wind_gust", "2"),
    ];
    for (name, value) in cases {
        let mut p = Params::default();
        let err = p.set(name, value).expect_err(name).to_string();
        assert!(err.starts_with(name), "'{err}' names {name}");
        assert!(
            err.contains("allowed") || err.contains("expected"),
            "'{err}' gives the range"
        );
        assert!(!err.contains('\n'), "one line: {err}");
        assert_eq!(p, Params::default(), "a rejected value changes nothing");
    }
    let err = Params::default()
        .set("stiffness", "3")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("unknown parameter 'stiffness'") && err.contains("alpha"),
        "{err}"
    );
    let err = Params::default().set("k", "abc").unwrap_err().to_string();
    assert!(err.contains("k = 'abc'"), "{err}");
    let p = Params {
        k: f32::NAN,
        ..Params::default()
    };
    assert!(Simulation::new(p)
        .unwrap_err()
        .to_string()
        .starts_with("k = NaN"));
}

#[test]
fn parameter_change_causes_no_jump_and_mesh_change_rebuilds() {
    let mut sim = Simulation::new(Params::default()).unwrap();
    for f in 0..40 {
        sim.step(&wave_input(f));
    }
    let before = sim.positions().to_vec();
    let mut twin = sim.clone();
    let mut p = sim.params().clone();
    p.k *= 3.0;
    p.alpha = 0.8;
    p.mu = 15.0;
    sim.set_params(p.clone()).unwrap();
    assert_eq!(
        sim.positions(),
        &before[..],
        "setting parameters moves nothing"
    );
    sim.step(&wave_input(40));
    twin.step(&wave_input(40));
    let differs = sim
        .positions()
        .iter()
        .zip(twin.positions())
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    let moved = twin
        .positions()
        .iter()
        .zip(&before)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(differs > 0.0, "the new parameters take effect");
    assert!(
        differs < 0.25 * moved,
        "the change departs {differs} m from the unchanged twin, which moved {moved} m"
    );

    p.nx = 20;
    p.ny = 30;
    sim.set_params(p).unwrap();
    assert_eq!(sim.positions().len(), 600);
    assert_eq!(sim.grid().nx, 20);
}

#[test]
fn non_finite_input_and_blow_up_are_recovered() {
    let mut sim = Simulation::new(still_params(10)).unwrap();
    let nan = FrameInput {
        pole: PoleDrive::Force(Vec3::new(f32::NAN, 0.0, 0.0)),
        grab: Some(Grab {
            point: 99_999,
            target: Vec3::ZERO,
        }),
    };
    for _ in 0..10 {
        sim.step(&nan);
    }
    assert!(sim.positions().iter().all(|x| x.is_finite()));

    let mut p = still_params(10);
    p.apply_method(Method::Explicit);
    p.k = 1.0e4;
    p.constraints = false;
    let mut sim = Simulation::new(p).unwrap();
    let mut recovered = false;
    for f in 0..60 {
        recovered |= sim.step(&wave_input(f)).recovered;
        assert!(sim
            .positions()
            .iter()
            .all(|x| x.is_finite() && x.length() < BLOWUP_DISTANCE));
    }
    assert!(recovered && sim.recoveries() > 0);

    // With the contact stages on, a sub-step whose integrator blew the cloth up ends the
    // frame there: contacts and untangling on such a cloth took minutes a frame at 512 x 512.
    // The clock still moves on by the whole frame.
    let mut p = still_params(20);
    (p.self_collision, p.solid_pole) = (true, true);
    p.integrator = drape::sim::Integrator::Explicit;
    p.k = 1.0e6;
    // The pole's settling passes, three more rounds of the pass a sub-step, carry this
    // cloth through its first frame; the blow-up is what is tested here.
    p.pole_passes = 0;
    let mut sim = Simulation::new(p).unwrap();
    let report = sim.step(&FrameInput::default());
    assert!(report.recovered);
    let substeps = sim.params().effective_substeps();
    assert!(
        report.substeps_completed < substeps,
        "{} of {substeps} sub-steps run on a blown-up cloth",
        report.substeps_completed
    );
    let dt = f64::from(sim.params().time_step);
    assert!(
        (sim.time() - dt).abs() < 1e-9,
        "the clock: {} s",
        sim.time()
    );
}

/// Constraint iterations over 30 frames of a 30 x 30 flag driven by `drive(frame)`.
#[test]
fn distribution_cuts_constraint_iterations_under_a_strong_force() {
    // The paper's claim at test size, in its own setting (Fig. 4a): a strong force on S,
    // reversing every 5 frames. Gravity is off so that the iterations counted are the
    // force's: under gravity the pass is saturated by the sag alone (see README).
    let force =
        |f: usize| PoleDrive::Force(Vec3::Z * if (f / 5) % 2 == 0 { 0.024 } else { -0.024 });
    let (with, without) = (
        distribution_iterations(true, 0.6, 0.0, force),
        distribution_iterations(false, 0.6, 0.0, force),
    );
    eprintln!("force mode: constraint iterations with distribution {with}, without {without}");
    assert!(
        with < without,
        "iterations with distribution {with} < without {without}"
    );
}

#[test]
fn every_preset_validates_and_the_new_knobs_reject_bad_values() {
    for &m in Method::ALL {
        let p = Params::preset(m);
        assert_eq!(p.validate(), Ok(()), "{m}");
        assert_eq!(p.method(), Some(m), "{m} is recognised as itself");
        let mut q = Params::preset(Method::Paper);
        q.set("method", m.name()).unwrap();
        assert_eq!(q.method(), Some(m), "--set method={m}");
    }
    // The paper's presets stay the paper's: one step per frame, literal constants.
    for m in [Method::Paper, Method::Provot, Method::Explicit] {
        let p = Params::preset(m);
        assert_eq!((p.substeps, p.effective_substeps()), (1, 1), "{m}");
        assert_eq!((p.k, p.pass_margin, p.wind_every), (0.05, 0.0, 1), "{m}");
        assert!(!(p.explicit_external || p.pass_last || p.mesh_scaling || p.outward));
        assert_eq!(p.bend_stiffness(), 0.05 * p.bend_fraction);
    }
    let mut p = Params::default();
    assert_eq!(p.method(), Some(Method::Drape), "the default is drape");
    for (name, value, range) in [
        ("pass_margin", "0.95", "0 ..= 0.9"),
        ("compliance", "-1", "0 ..= 10"),
        ("bend_compliance", "NaN", "0 ..= 1e9"),
        ("bend_modulus", "2", "0 ..= 1"),
        ("wind_every", "0", "1 ..= 64"),
    ] {
        let err = p.set(name, value).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(range), "{name}: {err}");
        assert_eq!(err.lines().count(), 1);
    }
    assert_eq!(p, Params::default(), "a rejected value changes nothing");
    assert!(p.set("mesh_scaling", "maybe").is_err());
    assert!(p.set("integrator", "xpbd").is_ok());
}

#[test]
fn mesh_scaling_keeps_the_material_and_scales_the_steps() {
    let mut p = Params::default();
    let coarse = (p.material(), p.effective_substeps());
    p.nx = 128;
    p.ny = 128;
    let fine = (p.material(), p.effective_substeps());
    assert_eq!(coarse.0.stretch_modulus, fine.0.stretch_modulus);
    assert!((coarse.0.bending_modulus - fine.0.bending_modulus).abs() < 1e-12);
    assert_eq!(coarse.0.area_density, fine.0.area_density);
    assert_eq!(coarse.1, p.substeps);
    // With the coarse levels the preset's own; without, as the points across.
    assert!(p.coarse_levels);
    assert_eq!(fine.1, p.substeps);
    p.coarse_levels = false;
    assert_eq!(
        p.effective_substeps(),
        (p.substeps as f32 * 127.0 / 49.0).ceil() as u32
    );
    p.coarse_levels = true;
    assert_eq!(
        p.effective_iterations(),
        2 * p.max_iterations,
        "passes grow too at 128"
    );
    p.nx = 20;
    p.ny = 20;
    assert_eq!(
        p.effective_iterations(),
        p.max_iterations,
        "never fewer passes"
    );
    p.nx = 128;
    p.ny = 128;
    // Without it (the paper's presets) the bend springs keep their literal constant.
    p.apply_method(Method::Paper);
    p.nx = 50;
    let k50 = p.bend_stiffness();
    p.nx = 128;
    assert_eq!(p.bend_stiffness(), k50);
}

#[test]
fn xpbd_two_points_match_a_hand_computation() {
    use drape::sim::testing::{xpbd_project, XpbdScratch};
    let rest = 1.0f32;
    let grid = two_point_grid(rest);
    let (alpha, m, h) = (0.01f32, 0.5f32, 0.1f32);
    // Point 0 held, point 1 free at 1.5: C = 0.5, α̃ = α / h², Δλ = −C / (1/m + α̃), and the
    // free point moves by Δλ / m along the spring.
    let mut x = points(&[Vec3::ZERO, Vec3::new(1.5, 0.0, 0.0)]);
    let (exec, params) = (Exec::serial(), Params::default());
    let context = |weights| StepContext {
        point_mass: m,
        ..StepContext::new(&exec, &grid, &params, h, weights)
    };
    let ctx = context(&[0.0, 1.0]);
    xpbd_project(&ctx, &mut x, [alpha; 3], 1, &mut XpbdScratch::default());
    let tilde = f64::from(alpha) / f64::from(h * h);
    let dl = -0.5 / (1.0 / f64::from(m) + tilde);
    let expected = 1.5 + dl / f64::from(m);
    assert!(
        (f64::from(x.get(1).x) - expected).abs() < 1e-6,
        "{} vs {expected}",
        x.get(1).x
    );
    assert_eq!(x.get(0), Vec3::ZERO, "the held point stays");
    // Both free and rigid: each moves half way, so the spring is at rest length.
    let mut x = points(&[Vec3::ZERO, Vec3::new(0.0, 1.5, 0.0)]);
    let ctx = context(&[1.0, 1.0]);
    xpbd_project(&ctx, &mut x, [0.0; 3], 1, &mut XpbdScratch::default());
    assert!((x.get(0).y - 0.25).abs() < 1e-6 && (x.get(1).y - 1.25).abs() < 1e-6);
}

#[test]
fn xpbd_with_zero_compliance_holds_every_length() {
    use drape::sim::testing::{xpbd_project, XpbdScratch};
    let p = Params {
        nx: 12,
        ny: 9,
        ..Params::preset(Method::Xpbd)
    };
    let grid = ClothGrid::new(&p);
    // The sheet stretched by 30 % in its plane, its top corner at the pole held.
    let stretched: Vec<Vec3> = grid.rest_positions.iter().map(|r| *r * 1.3).collect();
    let mut x = points(&stretched);
    let mut w = vec![1.0; grid.len()];
    w[grid.attached[0] as usize] = 0.0;
    // Rigid structural springs; shear and bending nearly free (rigid shear and bend springs
    // on top over-determine the grid, and Gauss–Seidel then converges far more slowly).
    let exec = Exec::serial();
    let ctx = StepContext {
        point_mass: 1e-3,
        ..StepContext::new(&exec, &grid, &p, 1.0 / 300.0, &w)
    };
    xpbd_project(
        &ctx,
        &mut x,
        [0.0, 1.0e6, 1.0e6],
        2000,
        &mut XpbdScratch::default(),
    );
    let x = x.to_vec3();
    let s = &grid.springs;
    let worst = (0..s.structural_end)
        .map(|i| ((x[s.b[i] as usize] - x[s.a[i] as usize]).length() / s.rest[i] - 1.0).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "worst relative length error {worst}");
}

#[test]
fn drape_settles_within_tau_c_in_still_air() {
    let p = Params {
        wind_speed: 0.0,
        ..Params::default()
    };
    let tau_c = p.tau_c;
    let mut sim = Simulation::new(p).unwrap();
    // Not only on the last frame: on every one of the last 60, once it has come to rest
    // (a flag that kept swinging was past it on most of them).
    for frame in 1..=150 {
        sim.step(&FrameInput::default());
        let m = sim.metrics();
        assert!(
            frame <= 90 || m.max_strain <= tau_c + 0.01,
            "max strain {} at frame {frame} in still air",
            m.max_strain
        );
    }
    assert_eq!(sim.recoveries(), 0);
}

#[test]
fn drape_falls_like_cloth_where_the_paper_falls_in_slow_motion() {
    use drape::bench::quality::{run_scene, Scene};
    let drape = run_scene(&Params::default(), Scene::Fall).unwrap();
    let paper = run_scene(&Params::preset(Method::Paper), Scene::Fall).unwrap();
    assert!(
        drape.fall_ratio >= 0.8,
        "drape falls at {}",
        drape.fall_ratio
    );
    assert!(
        paper.fall_ratio < drape.fall_ratio,
        "paper {} vs drape {}",
        paper.fall_ratio,
        drape.fall_ratio
    );
    let xpbd = run_scene(&Params::preset(Method::Xpbd), Scene::Fall).unwrap();
    assert!(xpbd.fall_ratio >= 0.8, "xpbd falls at {}", xpbd.fall_ratio);
    // The rows carry the exact counts: the paper's one slow step a frame folds the falling
    // flag through itself; drape's small steps do not.
    assert!(paper.self_intersections > 0, "paper folds through itself");
    assert_eq!((drape.self_intersections, drape.pole_crossings), (0, 0));
}

#[test]
fn drape_and_xpbd_are_deterministic_on_any_thread_count() {
    use drape::model::scenario::{Player, Scenario};
    for method in [Method::Drape, Method::Xpbd] {
        let run = |threads: u32| {
            let mut p = Params::preset(method);
            p.nx = 20;
            p.ny = 70;
            p.threads = threads;
            let mut sim = Simulation::new(p).unwrap();
            let mut player = Player::new(
                Scenario::parse(drape::bench::quality::WAVE_SCENARIO, "wave.ron").unwrap(),
            );
            for _ in 0..12 {
                player.step(&mut sim).unwrap();
            }
            sim.positions().to_vec()
        };
        let one = run(1);
        assert_eq!(one, run(1), "{method}: the same run twice");
        assert_eq!(one, run(2), "{method}: one thread and two");
    }
}

#[test]
fn the_workspace_drops_at_any_time() {
    use drape::sim::{FrameInput, PoleDrive, Simulation};
    let p = Params {
        nx: 20,
        ny: 14,
        ..Params::default()
    };
    let (mut kept, mut dropped) = (
        Simulation::new(p.clone()).unwrap(),
        Simulation::new(p).unwrap(),
    );
    for frame in 0..12 {
        let input = FrameInput {
            pole: PoleDrive::Follow(Vec3::new(0.03 * frame as f32, 0.0, 0.0)),
            grab: None,
        };
        let report = kept.step(&input);
        assert_eq!(
            report.times,
            Default::default(),
            "no clock reads unless asked"
        );
        dropped.drop_workspace();
        dropped.step(&input);
    }
    assert_eq!(
        kept.positions(),
        dropped.positions(),
        "the workspace holds no state"
    );
    assert_eq!(kept.velocities(), dropped.velocities());
    dropped.set_stage_timing(true);
    let timed = dropped.step(&FrameInput::default()).times;
    assert!(timed.forces > 0.0 && timed.integration > 0.0 && timed.constraints > 0.0);
}

#[test]
fn smoothing_keeps_a_free_cloths_momentum() {
    use drape::sim::testing::{keep_momentum, never_speed_up};
    // By hand: two free points moved by (0.3, 0, 0) and (0.1, 0.2, 0), one held point by
    // (1, 1, 1), and the cap already took (0.1, 0, 0) of the second one's move. What is
    // left, (0.3, 0, 0) and (0, 0.2, 0), has the mean (0.15, 0.1, 0): the free points'
    // shifts grow by that, the held one's not at all.
    let before = points(&[Vec3::ZERO, Vec3::ZERO, Vec3::ZERO]);
    let after = points(&[
        Vec3::new(0.3, 0.0, 0.0),
        Vec3::new(0.1, 0.2, 0.0),
        Vec3::ONE,
    ]);
    let mut shift = points(&[Vec3::ZERO, Vec3::new(0.1, 0.0, 0.0), Vec3::ZERO]);
    keep_momentum(&mut shift, &after, &before, &[1.0, 1.0, 0.0]);
    let shift = shift.to_vec3();
    for (got, want) in shift.iter().zip([
        Vec3::new(0.15, 0.1, 0.0),
        Vec3::new(0.25, 0.1, 0.0),
        Vec3::ZERO,
    ]) {
        assert!((*got - want).length() < 1e-6, "{got} against {want}");
    }
    // With the cap first, as the drape preset takes them: the velocities smoothing makes,
    // (after - before - shift) / h, sum to zero over the free points. Taking the mean of
    // the whole move on top of the cap took the capped part out twice, a drag that held a
    // released flag falling at 0.08 m/s against the pole (`drop` at 18 contact sub-steps).
    let n = 8;
    let grid = ClothGrid::new(&Params {
        nx: n,
        ny: n,
        ..Params::default()
    });
    let wobble = |i: usize, k: f32| {
        let t = i as f32 * k;
        Vec3::new(t.sin(), (1.7 * t).cos(), (0.3 * t).sin()) * 0.01
    };
    let fall = Vec3::new(0.0, -0.002, 0.0);
    let start: Vec<Vec3> = (0..n * n).map(|i| wobble(i, 0.7)).collect();
    let before: Vec<Vec3> = start.iter().map(|&s| s + fall).collect();
    let after: Vec<Vec3> = (0..n * n).map(|i| before[i] + wobble(i, 1.3)).collect();
    let weights: Vec<f32> = (0..n * n).map(|i| if i < n { 0.0 } else { 1.0 }).collect();
    let (start, before, after) = (points(&start), points(&before), points(&after));
    let mut shift = points(&vec![Vec3::ZERO; n * n]);
    never_speed_up(&Exec::serial(), &grid, &mut shift, &start, &after, &before);
    let capped = shift.to_vec3().iter().filter(|d| d.length() > 1e-6).count();
    assert!(
        capped > n,
        "the cap shifts {capped} points: too few to test"
    );
    keep_momentum(&mut shift, &after, &before, &weights);
    let (after, before, shift) = (after.to_vec3(), before.to_vec3(), shift.to_vec3());
    let added: Vec3 = (0..n * n)
        .filter(|&i| weights[i] > 0.0)
        .map(|i| after[i] - before[i] - shift[i])
        .sum();
    assert!(
        added.length() < 1e-6,
        "smoothing moved the free cloth along by {added}"
    );
    // A 20 x 20 flag let go in still air lands by its pole; smoothing's push used to send
    // it skating metres away across the ground.
    let drift = |keep: bool| {
        let mut p = still_params(20);
        p.smoothing_keeps_momentum = keep;
        // Alone: smoothing that never speeds a point up cannot push the cloth far either.
        p.smoothing_never_speeds = false;
        let mut sim = Simulation::new(p).unwrap();
        sim.release();
        for _ in 0..100 {
            sim.step(&FrameInput::default());
        }
        let c = sim.positions().iter().copied().sum::<Vec3>() / sim.positions().len() as f32;
        glam::Vec2::new(c.x, c.z).length()
    };
    let (kept, pushed) = (drift(true), drift(false));
    assert!(kept < 1.0, "kept: the flag lies {kept} m from the pole");
    assert!(
        pushed > 4.0 * kept,
        "without it the flag skates: {pushed} m against {kept} m"
    );
}

#[test]
fn contact_stages_take_at_least_the_contact_sub_steps() {
    let mut p = Params::default();
    assert_eq!(
        p.effective_substeps(),
        p.substeps,
        "no contact stage: the preset's own"
    );
    assert!(p.contact_substeps > p.substeps);
    p.solid_pole = true;
    assert_eq!(p.effective_substeps(), p.contact_substeps);
    p.solid_pole = false;
    p.self_collision = true;
    assert_eq!(p.effective_substeps(), p.contact_substeps);
    // Scaled with the points across, levels or not (the contact thickness shrinks with
    // the cells): twice at 99.
    p.nx = 99;
    assert!(p.coarse_levels);
    assert_eq!(p.effective_substeps(), 2 * p.contact_substeps);
    p.coarse_levels = false;
    assert_eq!(p.effective_substeps(), 2 * p.contact_substeps);
    // The paper's presets keep their one step a frame.
    let mut paper = Params::preset(Method::Paper);
    paper.self_collision = true;
    assert_eq!(paper.effective_substeps(), 1);
}

#[test]
fn smoothing_that_never_speeds_lets_a_flag_rest() {
    use drape::sim::testing::never_speed_up;
    // By hand on a 2 x 2 grid, all starts at 0: point 0 was moving at 1 and smoothing took
    // it to 2 (sped up: its start shifts to bring it back to 1, in its new direction);
    // point 1 was slowed from 2 to 1, and point 2 turned at the same speed (no shift for
    // either); point 3 did not move.
    let grid = ClothGrid::new(&Params {
        nx: 2,
        ny: 2,
        ..Params::default()
    });
    let before = points(&[Vec3::X, Vec3::new(0.0, 2.0, 0.0), Vec3::Z, Vec3::ZERO]);
    let after = points(&[
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::X,
        Vec3::ZERO,
    ]);
    let (start, mut shift) = (points(&[Vec3::ZERO; 4]), points(&[Vec3::ONE; 4]));
    never_speed_up(&Exec::serial(), &grid, &mut shift, &start, &after, &before);
    let shift = shift.to_vec3();
    for (got, want) in
        shift
            .iter()
            .zip([Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::ZERO, Vec3::ZERO])
    {
        assert!((*got - want).length() < 1e-6, "{got} against {want}");
    }
    // A drape flag left hanging in still air: smoothing every sub-step kept it swinging
    // round its pole; with the switch it settles.
    let energy = |never: bool| {
        let mut p = still_params(50);
        p.smoothing_never_speeds = never;
        let mut sim = Simulation::new(p).unwrap();
        for _ in 0..150 {
            sim.step(&FrameInput::default());
        }
        sim.metrics().kinetic_energy
    };
    let (calm, swinging) = (energy(true), energy(false));
    assert!(calm < 0.05, "with it: {calm} J after 150 frames");
    assert!(
        swinging > 4.0 * calm,
        "without it the flag swings on: {swinging} J against {calm} J"
    );
}

#[test]
fn a_grabbed_point_follows_its_target_no_faster_than_the_grab_speed() {
    let p = Params {
        grab_speed: 3.0,
        ..still_params(20)
    };
    let (h, speed) = (p.time_step, p.grab_speed);
    let mut sim = Simulation::new(p).unwrap();
    let corner = (20 * 20 - 1) as u32;
    let start = sim.positions()[corner as usize];
    // A target 1.04 m away, within the cloth's reach: at 3 m/s that is 11 frames, not one.
    let target = start + Vec3::new(-0.6, 0.6, 0.6);
    let input = FrameInput {
        grab: Some(Grab {
            point: corner,
            target,
        }),
        ..FrameInput::default()
    };
    let mut last = start;
    for frame in 1..=20 {
        sim.step(&input);
        let now = sim.positions()[corner as usize];
        let step = now.distance(last);
        assert!(step <= speed * h * 1.0001, "frame {frame}: moved {step} m");
        if frame == 1 {
            let expected = start + (target - start).normalize() * speed * h;
            assert!(
                now.distance(expected) < 1e-5,
                "heads straight for it: {now}"
            );
        }
        last = now;
    }
    assert!(last.distance(target) < 1e-5, "and gets there: {last}");
}

#[test]
fn smoothing_cannot_move_a_free_cloths_centre() {
    use drape::sim::testing::hold_centre;
    // By hand: two free points smoothed by (0.3, 0, 0) and (0.1, 0.2, 0), one held point by
    // (1, 1, 1). The free moves' mean, (0.2, 0.1, 0), comes out of the free points only.
    let before = points(&[Vec3::ZERO, Vec3::ZERO, Vec3::ZERO]);
    let mut after = points(&[
        Vec3::new(0.3, 0.0, 0.0),
        Vec3::new(0.1, 0.2, 0.0),
        Vec3::ONE,
    ]);
    hold_centre(&mut after, &before, &[1.0, 1.0, 0.0]);
    for (got, want) in after.to_vec3().iter().zip([
        Vec3::new(0.1, -0.1, 0.0),
        Vec3::new(-0.1, 0.1, 0.0),
        Vec3::ONE,
    ]) {
        assert!((*got - want).length() < 1e-6, "{got} against {want}");
    }
    // A 50 x 50 drape flag let go in still air piles up on the ground and lies still. With
    // smoothing's net push taken out of the velocities alone, the pile crept on for ever:
    // its fastest point moved 6.7 cm between frames 360 and 420.
    let mut sim = Simulation::new(still_params(50)).unwrap();
    sim.release();
    for _ in 0..360 {
        sim.step(&FrameInput::default());
    }
    let lying = sim.positions().to_vec();
    for _ in 0..60 {
        sim.step(&FrameInput::default());
    }
    let now = sim.positions();
    let most = (now.iter().zip(&lying))
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    let centre = |x: &[Vec3]| x.iter().copied().sum::<Vec3>() / x.len() as f32;
    let crept = centre(now).distance(centre(&lying));
    assert!(most < 5.0e-3, "a point of the pile moved {most} m in 2 s");
    assert!(crept < 1.0e-3, "the pile's centre crept {crept} m in 2 s");
}

/// The `drape` defaults hanging in a wind of `speed` m/s (gusts 0.3, heading −20°) on
/// `threads` threads.
fn in_wind(speed: f32, threads: u32) -> Simulation {
    let p = Params {
        wind_speed: speed,
        wind_gust: 0.3,
        wind_direction: -20.0,
        threads,
        ..Params::default()
    };
    Simulation::new(p).unwrap()
}

#[test]
fn a_15_m_s_gale_holds_tau_c_with_the_defaults() {
    let mut sim = in_wind(15.0, 1);
    let (mut over, mut worst, mut most) = (0.0f32, 0.0f32, 0u32);
    for frame in 1..=150 {
        let report = sim.step(&FrameInput::default());
        most = most.max(report.substeps);
        if frame >= 90 {
            let m = sim.strain_metrics();
            over += m.superelastic_fraction / 61.0;
            worst = worst.max(m.max_strain);
        }
    }
    assert!(over <= 0.01, "{:.2} % of springs over τc", 100.0 * over);
    assert!(worst <= 0.15, "max strain {worst}");
    // It took more effort than the preset's own to get there, within the budget.
    let (base, budget) = (sim.params().effective_substeps(), sim.substep_budget().1);
    assert!(most > base && most <= budget, "{most} of {base}..={budget}");
    // The same gale at the preset's fixed effort does not hold.
    let mut fixed = in_wind(15.0, 1);
    let mut p = fixed.params().clone();
    p.effort_follows_load = false;
    fixed.set_params(p).unwrap();
    let mut worst_fixed = 0.0f32;
    for frame in 1..=150 {
        fixed.step(&FrameInput::default());
        if frame >= 90 {
            worst_fixed = worst_fixed.max(fixed.strain_metrics().max_strain);
        }
    }
    assert!(worst_fixed > 0.2, "fixed effort: max strain {worst_fixed}");
}

#[test]
fn the_effort_chosen_is_the_same_on_one_two_and_three_threads() {
    let run = |threads: u32| {
        let mut sim = in_wind(12.0, threads);
        let substeps: Vec<u32> = (0..90)
            .map(|_| sim.step(&FrameInput::default()).substeps)
            .collect();
        (substeps, sim.positions().to_vec())
    };
    let one = run(1);
    assert!(
        one.0.iter().any(|&n| n > one.0[0]),
        "the gale raised the effort"
    );
    for threads in [2, 3] {
        let other = run(threads);
        assert_eq!(one.0, other.0, "{threads} threads");
        assert!(
            one.1
                .iter()
                .zip(&other.1)
                .all(|(a, b)| a.to_array() == b.to_array()),
            "{threads} threads: positions differ"
        );
    }
}

#[test]
fn effort_comes_back_and_does_not_flicker() {
    let mut p = in_wind(12.0, 1).params().clone();
    p.wind_gust = 0.0;
    let mut sim = Simulation::new(p.clone()).unwrap();
    let taken: Vec<u32> = (0..150)
        .map(|_| sim.step(&FrameInput::default()).substeps)
        .collect();
    let changes = taken.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(
        changes <= 8,
        "{changes} changes of effort in a steady gale: {taken:?}"
    );
    let base = sim.params().effective_substeps();
    assert!(taken[149] > base, "the gale still needs more: {taken:?}");
    p.wind_speed = 0.0;
    sim.set_params(p).unwrap();
    // A flag swinging down in still air can still load a frame taken at the preset's own
    // sub-steps; it is taken again a level up, which the effort then keeps for a while.
    let calm: Vec<u32> = (0..300)
        .map(|_| sim.step(&FrameInput::default()).substeps)
        .collect();
    assert!(
        calm.windows(30).any(|w| w.iter().all(|&n| n == base)),
        "never back to the preset's own {base} for a second in still air: {calm:?}"
    );
}

#[test]
fn effort_levels_step_through_the_budget_and_stop_at_it() {
    let mut p = Params::default();
    assert!(p.effort_follows_load);
    let at = |p: &Params| -> Vec<u32> { (0..6).map(|l| p.effort_substeps(l).0).collect() };
    assert_eq!(
        at(&p),
        [12, 18, 24, 36, 48, 48],
        "1, 1.5, 2, 3, 4 times, then the top"
    );
    assert_eq!(p.effort_substeps(usize::MAX).1, 4);
    // A smaller budget stops the levels below it.
    p.substeps_max = 30;
    assert_eq!(at(&p), [12, 18, 24, 24, 24, 24]);
    // A budget below the preset's own count never takes it lower.
    p.substeps_max = 4;
    assert_eq!(at(&p), [12; 6]);
    // Scaled with the mesh like the sub-steps themselves.
    p.substeps_max = 48;
    (p.nx, p.ny) = (99, 99);
    assert_eq!(
        at(&p),
        [12, 18, 24, 36, 48, 48],
        "the coarse levels keep them"
    );
    p.coarse_levels = false;
    assert_eq!(p.effort_substeps(0).0, 24, "12 times 2");
    assert_eq!(p.effort_substeps(4).0, 96, "48 times 2");
    p.coarse_levels = true;
    // Off, the count is the preset's whatever the level.
    p.effort_follows_load = false;
    assert_eq!(p.effort_substeps(3), (p.effective_substeps(), 0));
}

/// The `drape` flag at `n` x `n` at rest, stretched by `by` away from its hoist along its
/// width, with its held points' weights (S held).
fn scaled_flag(n: usize, by: f32) -> (ClothGrid, Points, Vec<f32>) {
    let p = Params {
        nx: n,
        ny: n,
        ..Params::default()
    };
    let grid = ClothGrid::new(&p);
    let origin = grid.rest_positions[0];
    let x: Vec<Vec3> = grid
        .rest_positions
        .iter()
        .map(|&r| r + Vec3::X * (r.x - origin.x) * (by - 1.0))
        .collect();
    let mut w = vec![1.0; x.len()];
    for &s in &grid.attached {
        w[s as usize] = 0.0;
    }
    (grid, points(&x), w)
}

/// RMS of the structural and shear strain past `tau_c` (0 within it), and the worst strain.
fn excess(grid: &ClothGrid, x: &Points, tau_c: f32) -> (f64, f32) {
    let s = &grid.springs;
    let (mut sum, mut worst) = (0.0f64, f32::MIN);
    for i in 0..s.constrained_len() {
        let strain = x.get(s.a[i] as usize).distance(x.get(s.b[i] as usize)) / s.rest[i] - 1.0;
        sum += f64::from((strain - tau_c).max(0.0)).powi(2);
        worst = worst.max(strain);
    }
    ((sum / s.constrained_len() as f64).sqrt(), worst)
}

#[test]
fn coarse_levels_take_out_a_stretch_spread_over_the_whole_flag() {
    use drape::sim::testing::Hierarchy;
    let tau = 0.05;
    for n in [64, 128] {
        let (grid, mut start, w) = scaled_flag(n, 1.2);
        // As in the pass, the tethers first.
        drape::sim::testing::tether(&Exec::serial(), &grid, &mut start, &w, tau);
        let (before, worst_before) = excess(&grid, &start, tau);
        let exec = Exec::for_mesh(1, start.len());
        let p = Params::default();
        let sweep = |x: &mut Points| {
            let ctx = StepContext::new(&exec, &grid, &p, 1.0 / 30.0, &w);
            strain_limit(&ctx, x, tau, 1, &mut ConstraintScratch::default());
        };
        let mut fine = start.clone();
        sweep(&mut fine);
        let mut levelled = start.clone();
        let shortened = Hierarchy::default().limit(&exec, &grid, &mut levelled, &w, tau, 1);
        // Bands of rows on two threads carry the corrections down to the same points.
        let mut banded = start.clone();
        let two = Exec::for_mesh(2, start.len());
        Hierarchy::default().limit(&two, &grid, &mut banded, &w, tau, 1);
        assert!(banded == levelled, "{n}: two threads differ from one");
        assert!(shortened > 0, "{n}: no coarse span was over");
        let (coarse_only, _) = excess(&grid, &levelled, tau);
        sweep(&mut levelled);
        let (fine_left, _) = excess(&grid, &fine, tau);
        let (levels_left, worst_levels) = excess(&grid, &levelled, tau);
        assert!(
            coarse_only < 0.6 * before,
            "{n}: the levels alone left {coarse_only:.4} of {before:.4}"
        );
        assert!(
            worst_levels <= worst_before,
            "{n}: worst strain {worst_levels} after the levels and a sweep, {worst_before} before"
        );
        assert!(
            levels_left < 0.5 * fine_left,
            "{n}: with the levels {levels_left:.4}, one fine sweep alone {fine_left:.4}"
        );
    }
}

#[test]
fn coarse_levels_leave_a_slack_flag_and_held_points_alone() {
    use drape::sim::testing::Hierarchy;
    let (grid, start, w) = scaled_flag(128, 0.9);
    let mut x = start.clone();
    let exec = Exec::serial();
    assert_eq!(
        Hierarchy::default().limit(&exec, &grid, &mut x, &w, 0.05, 1),
        0
    );
    assert_eq!(x.to_vec3(), start.to_vec3(), "a slack flag moved");
    // Stretched, with a point of the fly edge held as a grab holds it.
    let (grid, start, mut w) = scaled_flag(128, 1.2);
    let grabbed = grid.index(127, 40);
    w[grabbed] = 0.0;
    let mut x = start.clone();
    Hierarchy::default().limit(&exec, &grid, &mut x, &w, 0.05, 1);
    for (k, _) in w.iter().enumerate().filter(|(_, &w)| w == 0.0) {
        assert_eq!(x.get(k), start.get(k), "held point {k} moved");
    }
    assert_ne!(x.to_vec3(), start.to_vec3(), "nothing moved");
}

#[test]
fn a_20_m_s_gale_holds_tau_c_at_128_with_few_changes_of_effort() {
    let mut p = in_wind(20.0, 2).params().clone();
    p.nx = 128;
    p.ny = 128;
    let tau_c = p.tau_c;
    let mut sim = Simulation::new(p).unwrap();
    let (mut over, mut worst, mut changes, mut last) = (0.0f32, 0.0f32, 0, 0);
    let mut loaded = Vec::new();
    for frame in 1..=180 {
        let n = sim.step(&FrameInput::default()).substeps;
        if frame >= 31 {
            let m = sim.strain_metrics();
            over += m.superelastic_fraction / 150.0;
            worst = worst.max(m.max_strain);
            changes += (n != last) as u32;
            // Loaded as the effort reads it: past 1.1 τc with 0.2 % of springs over, or
            // past 1.3 τc.
            let share_loaded = m.max_strain > 1.1 * tau_c && m.superelastic_fraction > 0.002;
            if share_loaded || m.max_strain > 1.3 * tau_c {
                loaded.push((frame, n, m.max_strain));
            }
        }
        last = n;
    }
    assert!(over <= 0.01, "{:.2} % of springs over τc", 100.0 * over);
    assert!(worst <= 0.15, "max strain {worst}");
    assert!(loaded.is_empty(), "frames that ended loaded: {loaded:?}");
    assert!(
        changes <= 8,
        "the effort changed {changes} times in 150 frames"
    );
}

#[test]
fn a_frame_taken_again_takes_more_sub_steps_than_its_first_try() {
    // With a contact stage on, the effort's lower levels all take the contact floor's 30:
    // a loaded frame is taken again at the first level above it, never at the same count.
    let mut p = in_wind(20.0, 1).params().clone();
    p.solid_pole = true;
    let mut sim = Simulation::new(p).unwrap();
    let mut retaken = Vec::new();
    for _ in 0..40 {
        let r = sim.step(&FrameInput::default());
        if r.retaken_substeps > 0 {
            retaken.push((r.retaken_substeps, r.substeps));
        }
    }
    assert!(!retaken.is_empty(), "the gale loaded no frame");
    assert!(
        retaken.iter().all(|&(first, second)| second > first),
        "taken again at no more sub-steps: {retaken:?}"
    );
}

#[test]
fn the_drape_preset_at_128_is_the_same_on_one_two_and_three_threads() {
    let run = |threads: u32| {
        let mut p = in_wind(20.0, threads).params().clone();
        p.nx = 128;
        p.ny = 128;
        let mut sim = Simulation::new(p).unwrap();
        for _ in 0..15 {
            sim.step(&FrameInput::default());
        }
        sim.positions()
            .iter()
            .map(|v| v.to_array())
            .collect::<Vec<_>>()
    };
    let one = run(1);
    for threads in [2, 3] {
        assert!(one == run(threads), "{threads} threads: positions differ");
    }
}

#[test]
fn a_fabric_sets_its_measured_material_and_keeps_the_method_and_the_scene() {
    for &method in &[Method::Drape, Method::Paper, Method::Xpbd] {
        for &fabric in Fabric::ALL {
            let mut p = Params::preset(method);
            p.set("wind_speed", "9").unwrap();
            p.set("nx", "30").unwrap();
            p.set("fabric", fabric.name()).unwrap();
            let data = fabric.data();
            assert_eq!(p.method(), Some(method), "{fabric}: the method stays");
            assert_eq!((p.wind_speed, p.nx), (9.0, 30), "{fabric}: the scene stays");
            assert_eq!(p.fabric(), Some(fabric));
            let m = p.material();
            assert!(
                (m.area_density / data.area_density - 1.0).abs() < 1e-5,
                "{fabric}"
            );
            assert_eq!(p.tau_c, data.extensibility, "{fabric}");
            assert_eq!(p.bend_modulus, data.bend_modulus, "{fabric}");
            if method == Method::Drape {
                assert!((m.bending_modulus / data.bend_modulus - 1.0).abs() < 1e-5);
            }
            p.set("mass", "0.3").unwrap();
            assert_eq!(p.fabric(), None, "changed by hand it is custom");
        }
    }
    // Measured fabrics differ: denim is the heaviest and stiffest, the flag the lightest.
    let (denim, flag) = (Fabric::Denim.data(), Fabric::Flag.data());
    for &f in Fabric::ALL {
        let d = f.data();
        assert!(d.area_density <= denim.area_density && d.area_density >= flag.area_density);
        assert!(d.bend_modulus <= denim.bend_modulus && d.bend_modulus >= flag.bend_modulus);
    }
}

/// The flag of `fabric` hanging in 6 m/s: its mean height and worst strain over frames
/// 31-120.
fn hang_of(fabric: Fabric) -> (f32, f32) {
    let mut p = Params::default();
    p.set("fabric", fabric.name()).unwrap();
    let mut sim = Simulation::new(p).unwrap();
    let (mut height, mut worst) = (0.0, 0.0f32);
    for frame in 1..=120 {
        sim.step(&FrameInput::default());
        if frame > 30 {
            let x = sim.positions();
            height += x.iter().map(|p| p.y).sum::<f32>() / x.len() as f32 / 90.0;
            worst = worst.max(sim.strain_metrics().max_strain);
        }
    }
    (height, worst)
}

#[test]
fn a_heavier_fabric_hangs_lower_and_a_less_extensible_one_stretches_less() {
    let hangs: Vec<(Fabric, (f32, f32))> = Fabric::ALL.iter().map(|&f| (f, hang_of(f))).collect();
    let of = |f: Fabric| hangs.iter().find(|h| h.0 == f).unwrap().1;
    // The heaviest (denim, 246 g/m²) hangs lowest, the lightest (flag, 84) highest, and every
    // fabric between them by weight hangs between them.
    let (denim, flag) = (of(Fabric::Denim), of(Fabric::Flag));
    for &(f, (height, _)) in &hangs {
        if f != Fabric::Denim && f != Fabric::Flag {
            assert!(denim.0 < height && height < flag.0, "{f}: {hangs:?}");
        }
    }
    // Denim stretches at most 5.5 %, cotton 9.1 %, the flag 11 %.
    let cotton = of(Fabric::Cotton);
    assert!(
        denim.1 < cotton.1 && cotton.1 < flag.1,
        "worst strains {hangs:?}"
    );
    for &(f, (_, worst)) in &hangs {
        assert!(worst < f.data().extensibility * 1.5, "{f}: {worst}");
    }
}

/// The default flag (50 x 50, `drape`) with cloth point `point` grabbed from frame 31 toward
/// `targets[f − 31]` each frame `f` (the last one held): the worst strain over the grab, the
/// grabbed point's worst stretch of its tethers (distance over rest) and where it ends.
fn grab_run(
    point: (usize, usize),
    targets: &[Vec3],
    frames: usize,
    yields: bool,
) -> (f32, f32, Vec3) {
    let p = Params {
        grab_yields: yields,
        ..Params::default()
    };
    let mut sim = Simulation::new(p).unwrap();
    let i = sim.grid().index(point.0, point.1);
    let (mut worst, mut reach) = (0.0f32, 0.0f32);
    for f in 1..=frames {
        let grab = (f > 30).then(|| Grab {
            point: i as u32,
            target: targets[(f - 31).min(targets.len() - 1)],
        });
        sim.step(&FrameInput {
            grab,
            ..FrameInput::default()
        });
        if f > 30 {
            worst = worst.max(sim.strain_metrics().max_strain);
            let x = sim.positions();
            for &(q, s, rest) in &sim.grid().tethers {
                if q as usize == i {
                    reach = reach.max(x[i].distance(x[s as usize]) / rest);
                }
            }
        }
    }
    (worst, reach, sim.positions()[i])
}

#[test]
fn a_grab_dragged_past_the_cloths_reach_stops_where_the_cloth_is_taut_and_comes_back() {
    // A metre past where the taut cloth can follow for two seconds, then back within reach.
    let (far, back) = (Vec3::new(1.4, 2.2, 0.5), Vec3::new(0.6, 2.1, 0.2));
    let mut targets = vec![far; 60];
    targets.push(back);
    let (worst, reach, end) = grab_run((40, 10), &targets, 150, true);
    let tau_c = Params::default().tau_c;
    assert!(worst <= 0.3, "no spike: worst strain {worst}");
    assert!(
        reach <= 1.0 + tau_c,
        "the grabbed point stays within reach: {reach}"
    );
    assert!(
        end.distance(back) < 0.02,
        "it follows the cursor back: {end}"
    );
    // Without yielding, the grabbed point is pulled out of the flag.
    let (worst, reach, _) = grab_run((40, 10), &targets, 100, false);
    assert!(worst > 5.0 && reach > 1.5, "{worst} {reach}");
}

#[test]
fn a_fast_grab_across_the_flag_and_a_fling_round_the_pole_stay_within_0_3() {
    // A point near the fly pulled at the grab speed to behind the pole.
    let (worst, _, _) = grab_run((45, 25), &[Vec3::new(-0.3, 1.9, 0.1)], 90, true);
    assert!(worst <= 0.3, "across: worst strain {worst}");
    // The bottom fly corner whirled round the pole, 0.9 m out, a turn a second.
    let circle: Vec<Vec3> = (0..40)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / 30.0;
            Vec3::new(0.9 * a.cos(), 1.6, 0.9 * a.sin())
        })
        .collect();
    let (worst, _, _) = grab_run((49, 49), &circle, 80, true);
    assert!(worst <= 0.3, "fling: worst strain {worst}");
}
