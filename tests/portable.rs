//! The portable copies of the SIMD kernels, which processors without AVX2 run: forced on
//! here (a switch global to this test process, so these tests live in their own binary).

use drape::sim::testing::{simd_level, use_portable_kernels, SimdLevel};
use drape::sim::{FrameInput, Grab, Params, PoleDrive, Simulation};
use glam::Vec3;

/// A strongly driven flag over 70 rows (three constraint bands), on `threads`: the pass in
/// `drape`'s outward order (columns transposed) or, with `!outward`, the row springs in two
/// colours.
fn run(threads: u32, portable: bool, outward: bool) -> (Vec<Vec3>, f32, u64) {
    use_portable_kernels(portable);
    let p = Params {
        nx: 33,
        ny: 70,
        tethers: true,
        outward,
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
fn portable_kernels_give_the_simd_bits_on_any_thread_count() {
    use_portable_kernels(false);
    assert!(
        simd_level() > SimdLevel::Portable,
        "this processor has no SIMD copy to compare the portable kernels with"
    );
    for outward in [true, false] {
        let (simd, simd_strain, _) = run(1, false, outward);
        let (one, strain, recoveries) = run(1, true, outward);
        assert_eq!(simd_level(), SimdLevel::Portable);
        for threads in [2, 3] {
            assert!(
                run(threads, true, outward).0 == one,
                "portable, outward {outward}: {threads} threads differ from one"
            );
        }
        assert_eq!(recoveries, 0);
        assert!(one.iter().all(|p| p.is_finite()));
        // One formula, no FMA: every copy rounds alike.
        assert!(
            one == simd,
            "outward {outward}: the portable kernels' positions differ from the SIMD ones"
        );
        assert_eq!(strain.to_bits(), simd_strain.to_bits());
    }
}
