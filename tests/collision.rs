//! Contact that cannot cross (per-point motion bounds and their response), and the exact
//! intersection metric that judges it, on hand-made cloth and in the shipped scenes.

use drape::model::scenario::{Player, Scenario};
use drape::sim::testing::{
    pole_crossings, segment_crosses_pole, segment_hits_triangle, self_intersections, Points,
    PoleCapsule, Reach, Window,
};
use drape::sim::{ClothGrid, Params, Simulation};
use glam::Vec3;

fn grid(nx: usize, ny: usize, width: f32) -> ClothGrid {
    ClothGrid::new(&Params {
        nx,
        ny,
        width,
        ..Params::default()
    })
}

/// A sheet folded in two along its middle row: the top half at z = +gap/2, the bottom half
/// under it at z = −gap/2.
fn folded(g: &ClothGrid, gap: f32) -> Vec<Vec3> {
    let m = g.ny / 2;
    (0..g.len())
        .map(|p| {
            let (i, j) = (p % g.nx, p / g.nx);
            let x = i as f32 * g.cell;
            if j < m {
                Vec3::new(x, j as f32 * g.cell, gap / 2.0)
            } else {
                Vec3::new(x, (2 * m - 1 - j) as f32 * g.cell, -gap / 2.0)
            }
        })
        .collect()
}

/// A pole out of everything's way.
const FAR_POLE: PoleCapsule = PoleCapsule {
    foot: Vec3::new(100.0, 0.0, 100.0),
    length: 2.6,
    radius: 0.008,
};

/// Move every point by `motion(step, point)` for `steps` steps with no response: each step
/// truncated to the bounds, rebuilt (at most three times a step) while more than 1 % of
/// the points were truncated, as the solver does. `check` sees every step's positions.
fn drive(
    g: &ClothGrid,
    start: &[Vec3],
    pole: impl Fn(usize) -> PoleCapsule,
    steps: usize,
    motion: impl Fn(usize, usize, Vec3) -> Vec3,
    mut check: impl FnMut(usize, &[Vec3], &PoleCapsule),
) {
    let reach = Reach {
        query: 0.7 * g.cell,
    };
    let mut x = Points::default();
    x.load(start);
    let mut window = Window::default();
    window.rebuild(g, &x, &pole(0), &[], reach);
    let mut wanted = Points::default();
    for step in 1..=steps {
        let capsule = pole(step);
        wanted.load(
            &(0..g.len())
                .map(|i| x.get(i) + motion(step, i, x.get(i)))
                .collect::<Vec<_>>(),
        );
        x.copy_from(&wanted);
        let mut count = window.truncate(&mut x, capsule.foot);
        let mut rebuilds = 0;
        while count > g.len() / 100 && rebuilds < 3 {
            window.rebuild(g, &x, &capsule, &[], reach);
            x.copy_from(&wanted);
            count = window.truncate(&mut x, capsule.foot);
            rebuilds += 1;
        }
        check(step, &x.to_vec3(), &capsule);
    }
}

#[test]
fn sheets_driven_head_on_without_a_response_cross_nothing() {
    let g = grid(12, 12, 0.24);
    let m = g.ny / 2;
    let start = folded(&g, 0.03);
    assert_eq!(self_intersections(&g, &start), 0);
    // Each layer at 5 m/s straight at the other, 1/360 s a step: 14 mm a step, so a step
    // unbounded would carry the layers through each other at once.
    let speed = 5.0 / 360.0;
    let mut closest = f32::MAX;
    drive(
        &g,
        &start,
        |_| FAR_POLE,
        40,
        |_, i, _| {
            if i / g.nx < m {
                -Vec3::Z * speed
            } else {
                Vec3::Z * speed
            }
        },
        |step, x, _| {
            assert_eq!(self_intersections(&g, x), 0, "step {step}");
            // The middle of the two layers: how close they came.
            let (a, b) = (g.index(5, 2), g.index(5, 2 * m - 1 - 2));
            closest = closest.min((x[a].z - x[b].z).abs());
        },
    );
    // They were pressed together, not held apart from the start.
    assert!(closest < 0.003, "the layers stayed {closest} apart");
}

#[test]
fn a_sheet_thrown_at_the_pole_without_a_response_goes_neither_through_nor_round() {
    // A small sheet square to the x axis, its middle 3 cm in front of the pole, thrown at it
    // at 20 m/s: 56 mm a step against a pole 16 mm thick.
    let g = grid(5, 5, 0.08);
    let pole = PoleCapsule {
        foot: Vec3::new(0.0, 0.0, 0.0),
        length: 2.6,
        radius: 0.008,
    };
    let start: Vec<Vec3> = g
        .rest_positions
        .iter()
        .map(|p| Vec3::new(-0.03, 1.2 + p.y - 2.4 - 0.04, p.x - 0.04 - 0.012))
        .collect();
    assert_eq!(pole_crossings(&g, &start, &pole), 0);
    let mut nearest = f32::MAX;
    drive(
        &g,
        &start,
        |_| pole,
        30,
        |_, _, _| Vec3::X * (20.0 / 360.0),
        |step, x, capsule| {
            assert_eq!(pole_crossings(&g, x, capsule), 0, "step {step}");
            for &[a, b] in &g.edges {
                let (p, q) = (x[a as usize], x[b as usize]);
                assert!(!segment_crosses_pole(p, q, capsule), "step {step}");
            }
            nearest = x.iter().fold(nearest, |n, p| n.min(p.x.abs()));
            // Never past the pole's axis.
            assert!(x.iter().all(|p| p.x < 0.0), "step {step}: went round");
        },
    );
    assert!(
        nearest < 0.0085,
        "the sheet stopped {nearest} short of the axis"
    );
}

#[test]
fn a_pole_swept_through_a_sheet_carries_it_instead_of_crossing() {
    // The pole runs at 10 m/s through a sheet that does not move: the bounds are relative
    // to the pole, so the cloth in its way is carried along, never cut.
    let g = grid(6, 6, 0.1);
    let start: Vec<Vec3> = g
        .rest_positions
        .iter()
        .map(|p| Vec3::new(p.x - 0.05, 1.2 + p.y - 2.4, 0.0))
        .collect();
    let pole_at = |step: usize| PoleCapsule {
        foot: Vec3::new(0.0, 0.0, -0.05 + step as f32 * 10.0 / 360.0),
        length: 2.6,
        radius: 0.008,
    };
    let mut carried = 0.0f32;
    drive(
        &g,
        &start,
        pole_at,
        12,
        |_, _, _| Vec3::ZERO,
        |step, x, capsule| {
            assert_eq!(pole_crossings(&g, x, capsule), 0, "step {step}");
            assert_eq!(self_intersections(&g, x), 0, "step {step}");
            carried = x.iter().fold(carried, |c, p| c.max(p.z));
        },
    );
    assert!(carried > 0.1, "the pole carried the cloth only {carried} m");
}

/// A scene of `assets/scenarios/` (or still air) on the defaults, on `threads` threads.
fn scene(name: &str, threads: u32) -> (Simulation, Player) {
    let scenario = if name == "still" {
        Scenario::parse(
            r#"Scenario(frames: 240, set: [("wind_speed", "0")])"#,
            "still",
        )
        .unwrap()
    } else {
        let path = format!("assets/scenarios/{name}.ron");
        Scenario::load(std::path::Path::new(&path)).unwrap()
    };
    let mut p = Params {
        threads,
        ..Params::default()
    };
    assert!(p.contact, "contact is on by default");
    scenario.apply_initial(&mut p).unwrap();
    (Simulation::new(p).unwrap(), Player::new(scenario))
}

/// Play a scene through, judging every frame: nothing through itself or the pole, nothing
/// torn. Returns the largest strain and the last frame's kinetic energy.
fn judged(name: &str) -> (f32, f32) {
    let (mut sim, mut player) = scene(name, 1);
    let mut strain = 0.0f32;
    for frame in 1..=player.scenario().frames {
        player.step(&mut sim).unwrap();
        let m = sim.metrics();
        assert_eq!(
            (m.self_intersections, m.pole_crossings),
            (0, 0),
            "{name}, frame {frame}: through itself, through the pole"
        );
        strain = strain.max(m.max_strain);
    }
    assert_eq!(sim.recoveries(), 0, "{name}");
    assert!(strain <= 0.5, "{name}: torn, max strain {strain}");
    (strain, sim.metrics().kinetic_energy)
}

#[test]
fn the_hanging_and_waved_flag_never_crosses_and_keeps_its_strain() {
    for name in ["hang", "wave"] {
        let (strain, _) = judged(name);
        let limit = if name == "hang" { 0.15 } else { 0.5 };
        assert!(strain <= limit, "{name}: max strain {strain}");
    }
}

#[test]
fn folds_wraps_and_drops_never_cross() {
    for name in ["fold", "wrap", "drop"] {
        judged(name);
    }
}

#[test]
fn a_flag_in_still_air_crosses_nothing_and_comes_to_rest() {
    let (strain, kinetic) = judged("still");
    assert!(strain <= 0.15, "max strain {strain}");
    // At rest: 0.2 kg moving at 2 cm/s has 4e-5 J.
    assert!(kinetic < 4.0e-5, "still moving: {kinetic} J");
}

#[test]
fn contact_is_the_same_on_any_number_of_threads() {
    let run = |threads| {
        let (mut sim, mut player) = scene("fold", threads);
        // Through the grab's first frames (from frame 40), when the layers meet.
        for _ in 0..48 {
            player.step(&mut sim).unwrap();
        }
        sim.positions().to_vec()
    };
    let one = run(1);
    for threads in [2, 3] {
        assert!(
            one.iter()
                .zip(&run(threads))
                .all(|(a, b)| a.to_array() == b.to_array()),
            "{threads} threads"
        );
    }
}

#[test]
fn release_lets_the_flag_fall_to_the_ground() {
    let scenario = Scenario::load(std::path::Path::new("assets/scenarios/drop.ron")).unwrap();
    let mut p = Params::default();
    scenario.apply_initial(&mut p).unwrap();
    let mut sim = Simulation::new(p).unwrap();
    let top = sim.grid().attached[0] as usize;
    let mut player = Player::new(scenario);
    for _ in 0..19 {
        player.step(&mut sim).unwrap();
    }
    let held = sim.positions()[top];
    assert!(!sim.released());
    for _ in 19..120 {
        player.step(&mut sim).unwrap();
    }
    assert!(sim.released());
    // The corner that was tied to the pole lies on the ground now, and nothing is below it.
    assert!(held.y > 2.0);
    assert!(sim.positions()[top].y < 0.1, "{}", sim.positions()[top]);
    assert!(sim.positions().iter().all(|p| p.y >= 0.0));
    sim.reset();
    assert!(!sim.released());
}

#[test]
fn intersection_metric_counts_edges_through_triangles() {
    let g = grid(6, 6, 1.0);
    let flat: Vec<Vec3> = g
        .rest_positions
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.0))
        .collect();
    assert_eq!(self_intersections(&g, &flat), 0);
    // Lift point (0, 0) and lower point (1, 0) so the row edge between them, well away from
    // the rest, pierces the triangle of cell (3, 3) (points (3,3), (3,4), (4,3)) and no other.
    let mut x = flat.clone();
    let [a, b, c] = g.triangles[2 * (3 * (g.nx - 1) + 3)].map(|i| flat[i as usize]);
    let centre = (a + b + c) / 3.0;
    let (p, q) = (g.index(0, 0), g.index(1, 0));
    x[p] = centre + Vec3::new(-0.01, 0.0, 0.05);
    x[q] = centre + Vec3::new(0.01, 0.0, -0.05);
    assert!(segment_hits_triangle(x[p], x[q], [a, b, c]));
    assert_eq!(self_intersections(&g, &x), brute_intersections(&g, &x));
    // A single edge through a single triangle, on two triangles only.
    let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
    assert!(segment_hits_triangle(
        Vec3::new(0.2, 0.2, 1.0),
        Vec3::new(0.2, 0.2, -1.0),
        tri
    ));
    assert!(!segment_hits_triangle(
        Vec3::new(0.8, 0.8, 1.0),
        Vec3::new(0.8, 0.8, -1.0),
        tri
    ));
    assert!(!segment_hits_triangle(
        Vec3::new(0.2, 0.2, 1.0),
        Vec3::new(0.2, 0.2, 0.5),
        tri
    ));
}

/// Brute force: every edge against every triangle sharing no point with it.
fn brute_intersections(g: &ClothGrid, x: &[Vec3]) -> u32 {
    g.edges
        .iter()
        .flat_map(|e| g.triangles.iter().map(move |t| (e, t)))
        .filter(|(e, t)| !t.contains(&e[0]) && !t.contains(&e[1]))
        .filter(|(e, t)| {
            segment_hits_triangle(x[e[0] as usize], x[e[1] as usize], t.map(|i| x[i as usize]))
        })
        .count() as u32
}

#[test]
fn intersection_metric_matches_brute_force_on_a_crumpled_cloth() {
    let g = grid(14, 12, 1.0);
    let mut seed = 12345u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    };
    for spread in [0.02, 0.1, 0.5] {
        let mut x: Vec<Vec3> = g
            .rest_positions
            .iter()
            .map(|p| *p + Vec3::new(noise(), noise(), noise()) * spread)
            .collect();
        // One point flung far away makes triangles too big for the metric's grid.
        x[40] = Vec3::new(30.0, -20.0, 10.0);
        let exact = brute_intersections(&g, &x);
        assert!(
            spread < 0.1 || exact > 0,
            "a crumpled cloth intersects itself"
        );
        assert_eq!(self_intersections(&g, &x), exact, "spread {spread}");
    }
}

#[test]
fn one_edge_through_one_triangle_counts_exactly_one() {
    // A 3 x 2 cloth: cells 0 and 1, triangles [0, 3, 1], [1, 3, 4], [1, 4, 2], [2, 4, 5].
    // The column edge (2, 5) is stood upright through the middle of triangle [1, 3, 4].
    let g = grid(3, 2, 1.0);
    let mut x: Vec<Vec3> = g
        .rest_positions
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.0))
        .collect();
    assert_eq!(g.triangles[1], [1, 3, 4]);
    let [a, b, c] = g.triangles[1].map(|i| x[i as usize]);
    let centre = (a + b + c) / 3.0;
    x[2] = centre + Vec3::new(0.0, 0.0, 0.2);
    x[5] = centre - Vec3::new(0.0, 0.0, 0.2);
    assert_eq!(self_intersections(&g, &x), 1);
    // Lowered only half way, it no longer reaches the plane.
    x[5] = centre + Vec3::new(0.0, 0.0, 0.1);
    assert_eq!(self_intersections(&g, &x), 0);
}
