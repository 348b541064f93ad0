//! Property tests: random valid parameters and random inputs keep every value finite and the
//! points of S exactly on the pole.

use drape::sim::*;
use glam::Vec3;
use proptest::prelude::*;

fn params() -> impl Strategy<Value = Params> {
    (
        (
            2usize..10,
            2usize..10,
            0.0f32..100.0,
            0.0f32..=1.0,
            0.0f32..200.0,
        ),
        (
            0.01f32..0.5,
            1u32..4,
            0usize..3,
            any::<bool>(),
            any::<bool>(),
        ),
        (0.0f32..15.0, 0.0f32..1.0, 0.001f32..5.0),
    )
        .prop_map(
            |(
                (nx, ny, k, alpha, mu),
                (tau_c, substeps, method, edge, tethers),
                (wind, gust, mass),
            )| {
                let mut p =
                    Params::preset([Method::Paper, Method::Provot, Method::Explicit][method]);
                p.nx = nx;
                p.ny = ny;
                p.k = k;
                p.alpha = alpha;
                p.mu = mu;
                p.tau_c = tau_c;
                p.substeps = substeps;
                p.tethers = tethers;
                p.wind_speed = wind;
                p.wind_gust = gust;
                p.mass = mass;
                p.attachment = if edge {
                    Attachment::Edge
                } else {
                    Attachment::Corners
                };
                p
            },
        )
}

fn input() -> impl Strategy<Value = FrameInput> {
    let v = || {
        (-50.0f32..50.0, -50.0f32..50.0, -50.0f32..50.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    };
    (0u8..3, v(), proptest::option::of((0u32..100, v()))).prop_map(|(kind, v, grab)| FrameInput {
        pole: match kind {
            0 => PoleDrive::Hold,
            1 => PoleDrive::Follow(v * 0.05),
            _ => PoleDrive::Force(v),
        },
        grab: grab.map(|(point, target)| Grab {
            point,
            target: target * 0.05,
        }),
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn values_stay_finite_and_s_stays_on_the_pole(p in params(), inputs in proptest::collection::vec(input(), 1..40)) {
        let mut sim = Simulation::new(p).unwrap();
        for input in &inputs {
            sim.step(input);
            prop_assert!(sim.positions().iter().all(|x| x.is_finite()));
            prop_assert!(sim.velocities().iter().all(|v| v.is_finite()));
            let pole = sim.pole();
            for &s in &sim.grid().attached {
                let s = s as usize;
                prop_assert_eq!(sim.positions()[s], sim.grid().rest_positions[s] + pole.offset);
            }
            let m = sim.metrics();
            prop_assert!(m.max_strain.is_finite() && m.zigzag.is_finite() && m.total_energy().is_finite());
        }
    }
}
