//! The portable constraint kernels, which processors without AVX2 run: forced on here (a
//! switch global to this test process, so these tests live in their own binary).

use drape::sim::testing::use_portable_kernels;
use drape::sim::{FrameInput, Grab, Params, PoleDrive, Simulation};
use glam::Vec3;

/// A strongly driven `paper` flag over 70 rows (three constraint bands), on `threads`.
fn run(threads: u32, portable: bool) -> (Vec<Vec3>, f32, u64) {
    use_portable_kernels(portable);
    let p = Params {
        nx: 33,
        ny: 70,
        tethers: true,
        threads,
        ..Params::default()
    };
    let mut sim = Simulation::new(p).unwrap();
    for f in 0..30 {
        let x = 0.3 * (f as f32 * 0.5).sin();
        sim.step(&FrameInput {
            pole: PoleDrive::Follow(Vec3::new(0.0, 0.0, x)),
            grab: (f > 10).then_some(Grab {
                point: 33 * 70 - 1,
                target: Vec3::new(1.0, 1.2, 0.3),
            }),
        });
    }
    (
        sim.positions().to_vec(),
        sim.metrics().max_strain,
        sim.recoveries(),
    )
}

#[test]
fn portable_kernels_are_deterministic_and_agree_with_the_simd_ones() {
    let (simd, simd_strain, _) = run(1, false);
    let (one, strain, recoveries) = run(1, true);
    for threads in [2, 3] {
        assert!(
            run(threads, true).0 == one,
            "portable: {threads} threads differ from one"
        );
    }
    assert_eq!(recoveries, 0);
    assert!(one.iter().all(|p| p.is_finite()));
    // The two paths round differently, so the states drift apart, but not far.
    let worst = one
        .iter()
        .zip(&simd)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(worst < 0.05, "largest gap between the paths {worst} m");
    assert!(
        (strain - simd_strain).abs() < 0.25 * simd_strain.max(0.1),
        "max strain {strain} against {simd_strain}"
    );
}
