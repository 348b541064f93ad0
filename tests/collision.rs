//! Self-collision, the solid pole, contact's motion bounds and the intersection metric, on
//! hand-made cloth.

use drape::sim::testing::{resolve_self_collisions, CollisionScratch, SelfContact};
use drape::sim::testing::{segment_hits_triangle, self_intersections};
use drape::sim::testing::{Exec, Points, StepContext};
use drape::sim::ClothGrid;
use drape::sim::Params;
use glam::Vec3;

/// The context a grid stage takes on `g` with `weights` (its knobs the defaults).
fn on<'a>(g: &'a ClothGrid, params: &'a Params, exec: &'a Exec, w: &'a [f32]) -> StepContext<'a> {
    StepContext::new(exec, g, params, params.time_step, w)
}

fn grid(nx: usize, ny: usize, width: f32) -> ClothGrid {
    ClothGrid::new(&Params {
        nx,
        ny,
        width,
        ..Params::default()
    })
}

/// A sheet folded in two along its middle row: the top half at z = +gap/2, the bottom half
/// under it at z = −gap/2, shifted by `shift` along x.
fn folded(g: &ClothGrid, gap: f32, shift: f32) -> Vec<Vec3> {
    let m = g.ny / 2;
    (0..g.len())
        .map(|p| {
            let (i, j) = (p % g.nx, p / g.nx);
            let x = i as f32 * g.cell;
            if j < m {
                Vec3::new(x, j as f32 * g.cell, gap / 2.0)
            } else {
                Vec3::new(x + shift, (2 * m - 1 - j) as f32 * g.cell, -gap / 2.0)
            }
        })
        .collect()
}

/// Throw the two layers of a folded sheet at each other at `speed` (m/s) and step them
/// `steps` times by `h` with self-collision after each, velocities following the positions;
/// returns the positions and the kinetic energy per unit mass after every step. The two
/// rows at the fold are held, as a hinge.
fn throw_together(
    g: &ClothGrid,
    start: Vec<Vec3>,
    speed: f32,
    steps: usize,
) -> Vec<(Vec<Vec3>, f32)> {
    let contact = SelfContact {
        thickness: 0.01,
        friction: 0.3,
        yielding: None,
    };
    let h = 1.0 / 900.0;
    let m = g.ny / 2;
    let mut x = Points::default();
    x.load(&start);
    let mut scratch = CollisionScratch::default();
    let held = |p: usize| p / g.nx == m - 1 || p / g.nx == m;
    let weights: Vec<f32> = (0..g.len())
        .map(|p| if held(p) { 0.0 } else { 1.0 })
        .collect();
    let mut v: Vec<Vec3> = (0..g.len())
        .map(|p| match (held(p), p / g.nx < m) {
            (true, _) => Vec3::ZERO,
            (false, true) => Vec3::new(0.0, 0.0, -speed),
            (false, false) => Vec3::new(0.0, 0.0, speed),
        })
        .collect();
    let mut out = Vec::new();
    for _ in 0..steps {
        let mut x0 = x.clone();
        for (p, v) in v.iter().enumerate() {
            x.set(p, x.get(p) + *v * h);
        }
        resolve_self_collisions(
            &on(g, &Params::default(), &Exec::serial(), &weights),
            &mut x,
            &mut x0,
            contact,
            &mut scratch,
        );
        for (p, v) in v.iter_mut().enumerate() {
            *v = (x.get(p) - x0.get(p)) / h;
        }
        let energy = v.iter().map(|v| 0.5 * v.length_squared()).sum::<f32>();
        out.push((x.to_vec3(), energy));
    }
    out
}

/// Edge–triangle intersections between the two layers, leaving out the held hinge's wall
/// (the cells between the fold's two rows), which only stands in for the fold.
fn layer_intersections(g: &ClothGrid, x: &[Vec3]) -> usize {
    let m = g.ny / 2;
    let wall = |p: u32| (p as usize) / g.nx == m - 1 || (p as usize) / g.nx == m;
    let tris: Vec<_> = g
        .triangles
        .iter()
        .filter(|t| !t.iter().any(|&p| wall(p)))
        .collect();
    g.edges
        .iter()
        .filter(|e| !wall(e[0]) && !wall(e[1]))
        .map(|e| {
            tris.iter()
                .filter(|t| !t.contains(&e[0]) && !t.contains(&e[1]))
                .filter(|t| {
                    let [a, b, c] = t.map(|i| x[i as usize]);
                    let (p, q) = (x[e[0] as usize], x[e[1] as usize]);
                    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
                    !(p.min(q).cmpgt(hi).any() || p.max(q).cmplt(lo).any())
                })
                .filter(|t| {
                    segment_hits_triangle(
                        x[e[0] as usize],
                        x[e[1] as usize],
                        t.map(|i| x[i as usize]),
                    )
                })
                .count()
        })
        .sum()
}

/// Smallest distance between a point of one layer and a point of the other that are not
/// grid neighbours, over the points four rows or more from the fold.
fn layer_gap(g: &ClothGrid, x: &[Vec3]) -> f32 {
    let m = g.ny / 2;
    let mut best = f32::MAX;
    for a in 0..g.len() {
        for b in 0..g.len() {
            let (ja, jb) = (a / g.nx, b / g.nx);
            // Away from the held hinge, whose wall only stands in for the fold.
            if ja + 4 < m && jb >= m + 4 {
                let (pa, pb) = (x[a], x[b]);
                // Only pairs one above the other count: the layer's plane distance.
                let above =
                    (pa.x - pb.x).abs() < 0.25 * g.cell && (pa.y - pb.y).abs() < 0.25 * g.cell;
                if above {
                    best = best.min((pa.z - pb.z).abs());
                }
            }
        }
    }
    best
}

#[test]
fn thrown_sheets_keep_apart_and_gain_no_energy() {
    for (n, shift) in [(20, 0.0), (20, 0.5), (50, 0.0), (50, 0.37)] {
        let g = grid(n, n, 1.0);
        let start = folded(&g, 0.06, shift * g.cell);
        assert_eq!(self_intersections(&g, &start), 0);
        let speed = 2.0;
        let moving = (g.len() - 2 * g.nx) as f32;
        let thrown = 0.5 * speed * speed * moving;
        let frames = throw_together(&g, start, speed, 30);
        for (k, (x, energy)) in frames.iter().enumerate() {
            if k % 5 == 4 {
                assert_eq!(
                    layer_intersections(&g, x),
                    0,
                    "{n}² shift {shift}: step {k}"
                );
            }
            assert!(
                *energy <= thrown * 1.001,
                "{n}²: step {k}: {energy} > {thrown}"
            );
            if shift == 0.0 {
                let gap = layer_gap(&g, x);
                assert!(gap > 0.01 - 0.002, "{n}²: step {k}: layers {gap} m apart");
            }
        }
        // The contact stopped the layers: most of the throw's energy is gone.
        let last = frames.last().unwrap().1;
        assert!(last < 0.5 * thrown, "{n}²: {last} of {thrown} left");
    }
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

use drape::sim::testing::{resolve_solid_contacts, PoleCapsule, SolidContact};

fn pole() -> PoleCapsule {
    PoleCapsule {
        foot: Vec3::ZERO,
        length: 2.6,
        radius: 0.008,
    }
}

const STILL: SolidContact = SolidContact {
    ground_friction: 0.0,
    pole_friction: 0.1,
    pole_shift: Vec3::ZERO,
    edge_reach: 0.1,
};

#[test]
fn a_point_hitting_the_pole_at_20_m_s_ends_outside_on_its_own_side() {
    let h = 1.0 / 900.0;
    for dir in [Vec3::X, -Vec3::X, Vec3::new(0.6, 0.0, 0.8)] {
        let start = -dir * 0.012 + Vec3::new(0.0, 1.2, 0.0);
        let end = start + dir * (20.0 * h);
        let (mut x, mut x0) = (Points::default(), Points::default());
        x.load(&[end]);
        x0.load(&[start]);
        resolve_solid_contacts(&mut x, &x0, &[1.0], &[], 0.0, &pole(), STILL);
        let p = x.get(0);
        let radial = glam::Vec2::new(p.x, p.z);
        assert!(
            radial.length() >= 0.008 * 0.999,
            "{dir}: {p} inside the pole"
        );
        assert!(
            radial.dot(glam::Vec2::new(-dir.x, -dir.z)) > 0.0,
            "{dir}: went through to {p}"
        );
    }
}

#[test]
fn an_edge_swept_across_the_pole_is_held_on_its_side() {
    // An edge 6 cm long, its middle 1.5 cm in front of the pole, moved 3 cm back: both ends
    // pass beside the pole, the middle would cross it.
    let h = 1.0 / 900.0;
    let start = [Vec3::new(-0.03, 1.2, 0.015), Vec3::new(0.03, 1.2, 0.015)];
    let end = start.map(|p| p - Vec3::Z * 0.03);
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&end);
    x0.load(&start);
    let _ = h;
    resolve_solid_contacts(&mut x, &x0, &[1.0, 1.0], &[[0, 1]], 0.0, &pole(), STILL);
    let (a, b) = (x.get(0), x.get(1));
    assert!(
        !drape::sim::testing::segment_crosses_pole(a, b, &pole()),
        "{a} {b}"
    );
    let mid = (a + b) * 0.5;
    assert!(mid.z > 0.0, "the edge went through the pole: {a} {b}");
}

#[test]
fn friction_on_the_pole_never_pushes_cloth_into_the_ground() {
    // An edge lying on the ground, swept from beside the pole into it while one end lifts
    // 1 cm: the pole's friction holds back the edge's climb, and must not push the end that
    // lies on the ground under it.
    let start = [Vec3::new(0.02, 0.0, -0.02), Vec3::new(0.02, 0.0, 0.02)];
    let end = [Vec3::new(0.0, 0.0, -0.02), Vec3::new(0.0, 0.01, 0.02)];
    let gripping = SolidContact {
        pole_friction: 1.0,
        ..STILL
    };
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&end);
    x0.load(&start);
    resolve_solid_contacts(&mut x, &x0, &[1.0, 1.0], &[[0, 1]], 0.0, &pole(), gripping);
    let (a, b) = (x.get(0), x.get(1));
    assert!(
        !drape::sim::testing::segment_crosses_pole(a, b, &pole()),
        "{a} {b}"
    );
    assert!(b.y < 0.01, "friction held back nothing: {b}");
    assert!(a.y >= 0.0, "under the ground: {a}");
}

/// A scenario of `assets/scenarios/` set up with both collision stages on, on `threads`
/// threads, ready to play.
fn with_stages(
    name: &str,
    threads: u32,
) -> (drape::sim::Simulation, drape::model::scenario::Player) {
    let path = format!("assets/scenarios/{name}.ron");
    let scenario = drape::model::scenario::Scenario::load(std::path::Path::new(&path)).unwrap();
    let mut p = Params::default();
    scenario.apply_initial(&mut p).unwrap();
    p.self_collision = true;
    p.solid_pole = true;
    p.threads = threads;
    let sim = drape::sim::Simulation::new(p).unwrap();
    (sim, drape::model::scenario::Player::new(scenario))
}

fn sim_positions(threads: u32) -> Vec<Vec3> {
    let (mut sim, mut player) = with_stages("fold", threads);
    // Through the grab's first frames (from frame 40), when the layers meet.
    for _ in 0..42 {
        player.step(&mut sim).unwrap();
    }
    sim.positions().to_vec()
}

#[test]
fn self_collision_is_deterministic_across_thread_counts() {
    let (one, two) = (sim_positions(1), sim_positions(2));
    assert!(one
        .iter()
        .zip(&two)
        .all(|(a, b)| a.to_array() == b.to_array()));
}

#[test]
fn release_lets_the_flag_fall_to_the_ground() {
    let scenario =
        drape::model::scenario::Scenario::load(std::path::Path::new("assets/scenarios/drop.ron"))
            .unwrap();
    let mut p = Params::default();
    scenario.apply_initial(&mut p).unwrap();
    let mut sim = drape::sim::Simulation::new(p).unwrap();
    let top = sim.grid().attached[0] as usize;
    let mut player = drape::model::scenario::Player::new(scenario);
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
fn cloth_wrapped_tight_round_the_pole_has_no_edge_left_through_it() {
    // Two rows of points wrapped round the pole just off its surface, a column every 1.7
    // rad, the first column held at the hoist (1.5 radii out), with the grid's rows,
    // columns and diagonals: every chord cuts through the pole. Pushes on neighbouring
    // chords share points and push each other back in; all must end outside.
    let (columns, r) = (7usize, 0.0095f32);
    let mut points = Vec::new();
    for row in 0..2 {
        for c in 0..columns {
            let (angle, radius) = (c as f32 * 1.7, if c == 0 { 0.012 } else { r });
            let y = 1.2 + row as f32 * 0.02;
            points.push(Vec3::new(radius * angle.cos(), y, radius * angle.sin()));
        }
    }
    let id = |row: usize, c: usize| (row * columns + c) as u32;
    let mut edges = Vec::new();
    for c in 0..columns - 1 {
        edges.push([id(0, c), id(0, c + 1)]);
        edges.push([id(1, c), id(1, c + 1)]);
        edges.push([id(0, c), id(1, c + 1)]);
        edges.push([id(0, c + 1), id(1, c)]);
    }
    for c in 0..columns {
        edges.push([id(0, c), id(1, c)]);
    }
    for e in &mut edges {
        e.sort();
    }
    edges.sort();
    let weights: Vec<f32> = (0..points.len())
        .map(|i| if i % columns == 0 { 0.0 } else { 1.0 })
        .collect();
    let crossing = |x: &Points| {
        edges
            .iter()
            .filter(|[a, b]| {
                drape::sim::testing::segment_crosses_pole(
                    x.get(*a as usize),
                    x.get(*b as usize),
                    &pole(),
                )
            })
            .count()
    };
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&points);
    x0.load(&points);
    assert!(crossing(&x) > 10, "the set-up does not cross the pole");
    resolve_solid_contacts(&mut x, &x0, &weights, &edges, 0.0, &pole(), STILL);
    assert_eq!(crossing(&x), 0, "edges left through the pole");
    for i in (0..points.len()).step_by(columns) {
        assert_eq!(x.get(i), points[i], "a held point moved");
    }
}

#[test]
fn untangling_leaves_no_new_crossing() {
    use drape::sim::testing::intersecting_pairs;
    use drape::sim::testing::{untangle, UntangleScratch, ZoneLimits};
    let g = grid(12, 12, 0.24);
    let start = folded(&g, 0.01, 0.0);
    assert_eq!(self_intersections(&g, &start), 0);
    // A 3 x 3 block of the upper layer driven 2 cm down, through the lower one, and a held
    // corner of the lower layer moved 1 mm aside.
    let block = |i: usize, j: usize| (4..7).contains(&i) && (2..5).contains(&j);
    let held = g.index(0, g.ny - 1);
    let end: Vec<Vec3> = (0..g.len())
        .map(|p| {
            let (i, j) = (p % g.nx, p / g.nx);
            match () {
                _ if block(i, j) => start[p] - Vec3::Z * 0.02,
                _ if p == held => start[p] + Vec3::X * 0.001,
                _ => start[p],
            }
        })
        .collect();
    assert!(self_intersections(&g, &end) > 0, "the block goes through");
    let weights: Vec<f32> = (0..g.len())
        .map(|p| if p == held { 0.0 } else { 1.0 })
        .collect();
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&end);
    x0.load(&start);
    let mut scratch = UntangleScratch::default();
    let none = CollisionScratch::default();
    let counts = untangle(
        &on(&g, &Params::default(), &Exec::serial(), &weights),
        &mut x,
        &x0,
        &ZoneLimits::NONE,
        &none,
        &mut scratch,
    );
    let after: Vec<Vec3> = (0..g.len()).map(|p| x.get(p)).collect();
    assert!(counts.crossings > 0 && counts.zoned > 0, "{counts:?}");
    assert_eq!(counts.left, 0);
    assert!(
        intersecting_pairs(&g, &after).is_empty(),
        "crossings left: {:?}",
        intersecting_pairs(&g, &after)
    );
    // Zones move as one at their mean motion: the free points' summed motion is kept.
    let motion = |x: &[Vec3]| {
        (0..g.len())
            .filter(|&p| p != held)
            .map(|p| x[p] - start[p])
            .sum::<Vec3>()
    };
    let (before_sum, after_sum) = (motion(&end), motion(&after));
    assert!(
        (before_sum - after_sum).length() < 1e-5,
        "momentum {before_sum} became {after_sum}"
    );
    assert_eq!(
        after[held], end[held],
        "the held point stays where it was driven"
    );
    // Points outside every zone are untouched.
    let zoned = scratch.zoned_points();
    for p in (0..g.len()).filter(|p| !zoned.contains(&(*p as u32))) {
        assert_eq!(after[p], end[p], "point {p} is in no zone");
    }
}

#[test]
fn untangling_without_crossings_moves_nothing() {
    use drape::sim::testing::{untangle, UntangleScratch, ZoneLimits};
    let g = grid(12, 12, 0.24);
    let start = folded(&g, 0.01, 0.0);
    // Both layers pressed to 2 mm apart: closer, but not through.
    let end: Vec<Vec3> = start
        .iter()
        .map(|p| Vec3::new(p.x, p.y, p.z * 0.2))
        .collect();
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&end);
    x0.load(&start);
    let weights = vec![1.0; g.len()];
    let counts = untangle(
        &on(&g, &Params::default(), &Exec::serial(), &weights),
        &mut x,
        &x0,
        &ZoneLimits::NONE,
        &CollisionScratch::default(),
        &mut UntangleScratch::default(),
    );
    assert_eq!((counts.crossings, counts.zoned), (0, 0));
    assert!((0..g.len()).all(|p| x.get(p) == end[p]));
}

/// The folded sheet of [`folded`] with a 3 x 3 block of its upper layer driven 5 cm through
/// the lower one, and what untangling makes of it under `limits`: the start, the end it was
/// given, and the positions it leaves.
fn block_through(
    g: &ClothGrid,
    lying: bool,
    limits: &drape::sim::testing::ZoneLimits,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    // Lying: the lower layer on the ground (y = 0), the upper one above it.
    let turn = |p: Vec3| {
        if lying {
            Vec3::new(p.x, p.z + 0.005, p.y)
        } else {
            p
        }
    };
    let start: Vec<Vec3> = folded(g, 0.01, 0.0).into_iter().map(turn).collect();
    let down = if lying { -Vec3::Y } else { -Vec3::Z };
    let block = |i: usize, j: usize| (4..7).contains(&i) && (2..5).contains(&j);
    let end: Vec<Vec3> = (0..g.len())
        .map(|p| match block(p % g.nx, p / g.nx) {
            true => start[p] + down * 0.05,
            false => start[p],
        })
        .collect();
    assert!(self_intersections(g, &end) > 0, "the block goes through");
    let (after, counts, _) = untangled(g, (&start, &end), &vec![1.0; g.len()], limits);
    assert!(counts.zoned > 0 && counts.left == 0, "{counts:?}");
    assert_eq!(self_intersections(g, &after), 0);
    (start, end, after)
}

/// Untangle hand-made layers moved from `start` to `end`, without a shared broad phase:
/// the positions after, the counts, and the points left in zones.
fn untangled(
    g: &ClothGrid,
    (start, end): (&[Vec3], &[Vec3]),
    weights: &[f32],
    limits: &drape::sim::testing::ZoneLimits,
) -> (Vec<Vec3>, drape::sim::testing::UntangleCounts, Vec<u32>) {
    use drape::sim::testing::{untangle, UntangleScratch};
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(end);
    x0.load(start);
    let mut scratch = UntangleScratch::default();
    let counts = untangle(
        &on(g, &Params::default(), &Exec::serial(), weights),
        &mut x,
        &x0,
        limits,
        &CollisionScratch::default(),
        &mut scratch,
    );
    let after: Vec<Vec3> = (0..g.len()).map(|p| x.get(p)).collect();
    (after, counts, scratch.zoned_points().to_vec())
}

/// The structural and shear springs that untangling left longer than `stretch` times their
/// rest length and longer than they were at the start.
fn stretched_by_untangling(
    g: &ClothGrid,
    (start, after): (&[Vec3], &[Vec3]),
    stretch: f32,
) -> usize {
    let s = &g.springs;
    (0..s.shear_end)
        .filter(|&k| {
            let (a, b) = (s.a[k] as usize, s.b[k] as usize);
            let now = after[a].distance(after[b]);
            now > s.rest[k] * stretch * 1.0001 && now > start[a].distance(start[b]) * 1.0001
        })
        .count()
}

#[test]
fn an_impact_zone_stretches_no_spring() {
    use drape::sim::testing::{ZoneLimits, ZoneSprings};
    let g = grid(12, 12, 0.24);
    let stretch = 1.05;
    let springs = ZoneLimits {
        springs: Some(ZoneSprings {
            cell: g.cell,
            stretch,
        }),
        ..ZoneLimits::NONE
    };
    // A zone moved as one at its mean motion stretches the springs at its border.
    let (start, _, rigid) = block_through(&g, false, &ZoneLimits::NONE);
    assert!(stretched_by_untangling(&g, (&start, &rigid), stretch) > 0);
    // Held to the springs, the zone takes in their far ends instead.
    let (start, _, held) = block_through(&g, false, &springs);
    assert_eq!(stretched_by_untangling(&g, (&start, &held), stretch), 0);
}

#[test]
fn an_impact_zone_never_takes_a_point_below_the_ground() {
    use drape::sim::testing::ZoneLimits;
    let g = grid(12, 12, 0.24);
    let below = |x: &[Vec3]| x.iter().filter(|p| p.y < 0.0).count();
    // The block is driven through the layer lying on the ground: its zone's mean motion
    // is downwards.
    let (start, end, free) = block_through(&g, true, &ZoneLimits::NONE);
    assert_eq!(below(&start), 0);
    let driven = below(&end);
    assert!(below(&free) > driven, "{} of {driven}", below(&free));
    let ground = ZoneLimits {
        ground: 0.0,
        ..ZoneLimits::NONE
    };
    let (_, _, kept) = block_through(&g, true, &ground);
    assert_eq!(below(&kept), 0);
}

#[test]
fn a_flag_in_still_air_settles_within_tau_c() {
    // The top hoist corner wraps round the solid pole. The pole's push used to leave the
    // springs wrapped round it stretched to twice τc; the pass and the pole settle them
    // between them now (`pole_passes`).
    let p = Params {
        wind_speed: 0.0,
        self_collision: true,
        solid_pole: true,
        threads: 1,
        ..Params::default()
    };
    let tau_c = p.tau_c;
    let mut sim = drape::sim::Simulation::new(p).unwrap();
    for frame in 1..=150 {
        sim.step(&drape::sim::FrameInput::default());
        let m = sim.metrics();
        assert_eq!(
            (m.self_intersections, m.pole_crossings),
            (0, 0),
            "frame {frame}: through itself, through the pole"
        );
        assert!(
            frame <= 90 || m.max_strain <= tau_c + 0.01,
            "max strain {} at frame {frame} in still air",
            m.max_strain
        );
    }
    assert_eq!(sim.recoveries(), 0);
}

#[test]
fn a_dropped_flag_piles_up_crossing_nothing() {
    let (mut sim, mut player) = with_stages("drop", 1);
    let mut lowest = f32::MAX;
    for frame in 1..=120 {
        player.step(&mut sim).unwrap();
        let (g, x) = (sim.grid(), sim.positions());
        let counts = (
            self_intersections(g, x),
            drape::sim::testing::pole_crossings(g, x, &sim.pole_capsule()),
        );
        assert_eq!(
            counts,
            (0, 0),
            "frame {frame}: through itself, through the pole"
        );
        lowest = x.iter().fold(lowest, |l, p| l.min(p.y));
        assert!(
            lowest >= sim.params().ground_height,
            "frame {frame}: {lowest} below the ground"
        );
    }
    assert!(sim.released());
    assert_eq!(sim.recoveries(), 0);
    // It reached the ground: the layers lie on one another there.
    assert!(
        lowest < sim.params().ground_height + 0.01,
        "lowest {lowest}"
    );
    // Untangling's zones come out the same on two threads.
    let (mut two, mut player) = with_stages("drop", 2);
    for _ in 0..120 {
        player.step(&mut two).unwrap();
    }
    assert!(sim
        .positions()
        .iter()
        .zip(two.positions())
        .all(|(a, b)| a.to_array() == b.to_array()));
}

#[test]
fn a_grabbed_point_gives_way_in_an_impact_zone_and_drives_none() {
    use drape::sim::testing::{UntangleCounts, ZoneLimits};
    let g = grid(12, 12, 0.24);
    let start = folded(&g, 0.01, 0.0);
    // A 3 x 3 block of the upper layer driven 3 cm down, through the lower one, its far
    // corner grabbed (driven with the block), and with the pole its near corner held still.
    let block = |i: usize, j: usize| (4..7).contains(&i) && (2..5).contains(&j);
    let (held, grabbed) = (g.index(4, 2), g.index(6, 4));
    let run = |pole: bool, limits: &ZoneLimits| -> (Vec<Vec3>, Vec<Vec3>, UntangleCounts, bool) {
        let still = |p: usize| pole && p == held;
        let end: Vec<Vec3> = (0..g.len())
            .map(|p| match block(p % g.nx, p / g.nx) && !still(p) {
                true => start[p] - Vec3::Z * 0.03,
                false => start[p],
            })
            .collect();
        assert!(self_intersections(&g, &end) > 0, "the block goes through");
        let weights: Vec<f32> = (0..g.len())
            .map(|p| if still(p) || p == grabbed { 0.0 } else { 1.0 })
            .collect();
        let (after, counts, zoned) = untangled(&g, (&start, &end), &weights, limits);
        (end, after, counts, zoned.contains(&(grabbed as u32)))
    };
    let yielding = ZoneLimits {
        yielding: Some(grabbed as u32),
        ..ZoneLimits::NONE
    };
    // One zone cannot follow two drivers: moved at their mean, it leaves the grabbed point
    // 1.5 cm from its neighbours in the zone, tears the springs between them, and cannot
    // take the grabbed point's edges back through the other layer.
    let (end, dragged, counts, _) = run(true, &ZoneLimits::NONE);
    assert_eq!(dragged[grabbed], end[grabbed]);
    assert!(stretched_by_untangling(&g, (&start, &dragged), 1.1) > 0);
    assert!(counts.left > 0 && self_intersections(&g, &dragged) > 0);
    // Giving way, the grabbed point moves with the zone the pole holds, and leaves with it.
    let (_, held_back, counts, zoned) = run(true, &yielding);
    assert!(counts.zoned > 0 && counts.left == 0, "{counts:?}");
    assert_eq!(self_intersections(&g, &held_back), 0);
    assert_eq!(held_back[held], start[held]);
    assert_eq!(
        held_back[grabbed], start[grabbed],
        "the grab waits with its zone"
    );
    assert!(zoned, "its velocity is the zone's");
    assert_eq!(stretched_by_untangling(&g, (&start, &held_back), 1.1), 0);
    // Without the pole it drives no zone either: driving one, it would drag the whole zone
    // through the cloth round it; giving way, it moves as its zone's free points do.
    let (end, free, counts, zoned) = run(false, &yielding);
    assert!(counts.zoned > 0 && counts.left == 0 && zoned, "{counts:?}");
    assert!(
        free[grabbed].distance(end[grabbed]) > 0.001,
        "the grab is not where it was driven"
    );
    assert_eq!(self_intersections(&g, &free), 0);
    let neighbour = g.index(5, 4);
    assert!(
        ((free[grabbed] - start[grabbed]) - (free[neighbour] - start[neighbour])).length() < 1e-6,
        "the grab moves as its zone"
    );
}

/// Play `fold` with both stages at `substeps` contact sub-steps for `frames` frames: no
/// spring torn past a strain of 0.5, nothing through itself or the pole, on any frame.
fn grab_across_the_flag_tears_nothing(substeps: u32, frames: u32) {
    let path = std::path::Path::new("assets/scenarios/fold.ron");
    let scenario = drape::model::scenario::Scenario::load(path).unwrap();
    let mut p = Params::default();
    scenario.apply_initial(&mut p).unwrap();
    (p.self_collision, p.solid_pole, p.contact_substeps) = (true, true, substeps);
    let mut sim = drape::sim::Simulation::new(p).unwrap();
    let mut player = drape::model::scenario::Player::new(scenario);
    for frame in 1..=frames {
        player.step(&mut sim).unwrap();
        let (g, x) = (sim.grid(), sim.positions());
        let (strain, _) = drape::sim::testing::strain_stats(g, x, sim.params().tau_c);
        assert!(
            strain < 0.5,
            "{substeps} sub-steps, frame {frame}: strain {strain}"
        );
        let pole = drape::sim::testing::pole_crossings(g, x, &sim.pole_capsule());
        assert_eq!((self_intersections(g, x), pole), (0, 0), "frame {frame}");
    }
    assert_eq!(sim.params().effective_substeps(), substeps);
}

#[test]
fn a_corner_grabbed_across_tears_nothing() {
    // The grab once held still in contacts and drove impact zones: at 18 sub-steps it
    // ploughed the cloth ahead of it (a spring in the fold at a strain of 1.2 from frame
    // 46), then dragged a zone through the cloth round it and tore (5.8 from frame 49).
    // The grab starts at frame 40 and reaches the hoist by frame 52.
    grab_across_the_flag_tears_nothing(18, 60);
}

#[test]
fn settling_passes_keep_a_grabbed_fold_apart() {
    // The settling passes after the contacts once moved the points self-collision had
    // just pushed, dragging the cloth round the grab back through its other layer: at 28
    // sub-steps the zones grew over the whole cloth and it tore from frame 81 (4.8).
    grab_across_the_flag_tears_nothing(28, 90);
}

#[test]
fn the_contacts_keep_at_most_half_a_cell_of_thickness() {
    let at = |n: usize| Params {
        nx: n,
        ny: n,
        ..Params::default()
    };
    let coarse = at(50);
    assert_eq!(coarse.contact_thickness(), coarse.thickness);
    // At 256 x 256 the default 1 cm is 2.5 cells: the cells just past a point's own ring
    // lie within it, so a sheet curving gently already touches itself, and a frame of the
    // hanging flag took 3.6 s instead of 0.24 s.
    let fine = at(256);
    assert_eq!(fine.contact_thickness(), 0.5 * fine.cell_size());
    assert!(fine.contact_thickness() < fine.thickness);
}

#[test]
fn a_driven_zone_leaves_no_rounding_crossing() {
    use drape::sim::testing::ZoneLimits;
    // The flag's bottom hoist corner crumpled against the pole (`wrap` at 28 contact
    // sub-steps, frame 56, cells (0..2, 47..50)): the edge (0, 47)-(0, 48) ends within
    // 1e-10 m of the plane of the triangle (1, 48), (0, 49), (1, 49), whose corner (0, 49)
    // is held and moves by 6e-11 m. The zone moves as that corner does; in f32 its free
    // points stay put, so the edge's end falls on the triangle's other side.
    let g = grid(2, 3, 0.02);
    let start = [
        Vec3::new(-0.008251672, 1.4262844, 0.0037364878),
        Vec3::new(-0.011072692, 1.4309137, 0.0005344174),
        Vec3::new(-0.00016749278, 1.41307, 0.010882953),
        Vec3::new(-0.0057626134, 1.4192431, 0.015887389),
        Vec3::new(0.012, 1.4000001, 1.7785107e-9),
        Vec3::new(-0.002150722, 1.4128553, 0.012656797),
    ];
    let mut end = start;
    end[1].z += -5.820766e-11;
    end[4].z += -6.132794e-11;
    let weights = [1.0, 1.0, 1.0, 1.0, 0.0, 1.0];
    let (after, counts, _) = untangled(&g, (&start, &end), &weights, &ZoneLimits::NONE);
    assert!(counts.crossings > 0, "the edge's end crosses: {counts:?}");
    assert_eq!(counts.left, 0, "{counts:?}");
    assert_eq!(self_intersections(&g, &after), 0);
    // Only by rounding's size: nothing moved more than a hundredth of a millimetre.
    for (a, e) in after.iter().zip(&end) {
        assert!(a.distance(*e) < 1.0e-4, "{a} from {e}");
    }
    assert_eq!(
        after[4], end[4],
        "the driven corner stays where it is driven"
    );
}

// Contact's motion bounds (not yet a stage): the guarantee alone, with no response, and
// the response on its own.

use drape::sim::testing::{pole_crossings, repel_layers, segment_crosses_pole};
use drape::sim::testing::{Reach, Response, Window};

fn folded_flat(g: &ClothGrid, gap: f32) -> Vec<Vec3> {
    folded(g, gap, 0.0)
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
    let start = folded_flat(&g, 0.03);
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
            // Every point of the upper layer is still above the one under it: a step that
            // carried the layers right through each other would cross nothing at its end.
            for p in (0..g.len()).filter(|&p| p / g.nx < m) {
                let under = g.index(p % g.nx, 2 * m - 1 - p / g.nx);
                assert!(x[p].z > x[under].z, "step {step}: point {p} went through");
            }
            // The middle of the two layers: how close they came.
            let (a, b) = (g.index(5, 2), g.index(5, 2 * m - 1 - 2));
            closest = closest.min((x[a].z - x[b].z).abs());
        },
    );
    // They were pressed together, not held apart from the start.
    assert!(closest < 0.003, "the layers stayed {closest} apart");
}

#[test]
fn a_sheet_thrown_at_the_pole_without_a_response_wraps_round_it_uncut() {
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
            // The points in the pole's way never pass its axis (the rest go by either side
            // and wrap round it).
            let mut blocked = x.iter().filter(|p| p.z.abs() < 0.008);
            assert!(blocked.clone().count() > 0);
            assert!(blocked.all(|p| p.x < 0.0), "step {step}: went through");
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

/// The response the tests push with: layers to 6 mm, the pole's surface to 2 mm.
const RESPONSE: Response = Response {
    offset: 0.006,
    friction: 0.3,
    pole_offset: 0.002,
    pole_friction: 0.1,
    pole_shift: Vec3::ZERO,
};

/// A sub-step from `start` to `end` with the bounds taken at `end`: the positions, the
/// sub-step's start and the window.
fn responding(
    g: &ClothGrid,
    start: &[Vec3],
    end: &[Vec3],
    pole: &PoleCapsule,
) -> (Points, Points, Window) {
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(end);
    x0.load(start);
    let mut window = Window::default();
    let reach = Reach {
        query: 0.7 * g.cell,
    };
    window.rebuild(g, &x, pole, &[], reach);
    (x, x0, window)
}

#[test]
fn the_response_pushes_a_layer_to_the_offset_and_adds_no_speed_it_had_not() {
    // Two layers 2 mm apart at the sub-step's start, pressed to 1 mm by its end: the push
    // takes them back out to the offset (6 mm), and only the 1 mm the sub-step closed
    // becomes speed; the rest moves the start too.
    let g = grid(12, 12, 0.24);
    let start = folded_flat(&g, 0.002);
    let end = folded_flat(&g, 0.001);
    let (mut x, mut x0, window) = responding(&g, &start, &end, &FAR_POLE);
    let weights = vec![1.0; g.len()];
    for _ in 0..8 {
        repel_layers(&mut x, &mut x0, &weights, &g, &window, RESPONSE);
    }
    let m = g.ny / 2;
    let (a, b) = (g.index(5, 2), g.index(5, 2 * m - 1 - 2));
    let gap = x.get(a).z - x.get(b).z;
    assert!(gap > 0.0055 && gap < 0.0065, "gap {gap}");
    // What the layers are left moving with (per step) along the push: the 4 mm the start
    // lacked moved the start too, and the 1 mm the sub-step closed only cancels the
    // approach, so nothing bounces.
    let moved = (x.get(a).z - x0.get(a).z, x.get(b).z - x0.get(b).z);
    assert!(moved.0.abs() < 1e-5 && moved.1.abs() < 1e-5, "{moved:?}");
    assert_eq!(self_intersections(&g, &x.to_vec3()), 0);
}

#[test]
fn the_pole_pushes_an_edge_near_it_out_to_its_offset_and_no_further() {
    use drape::sim::testing::repel_pole;
    // A 3 x 3 sheet standing in the x-y plane, its middle column 1 mm off the pole's
    // surface (9 mm from the axis); the pole's offset is 2 mm.
    let g = grid(3, 3, 0.04);
    let pole = PoleCapsule {
        foot: Vec3::ZERO,
        length: 2.6,
        radius: 0.008,
    };
    let start: Vec<Vec3> = (0..g.len())
        .map(|p| {
            let (i, j) = ((p % g.nx) as f32, (p / g.nx) as f32);
            Vec3::new(-0.02 + 0.02 * i, 1.2 + 0.02 * j, 0.009)
        })
        .collect();
    let (mut x, mut x0, window) = responding(&g, &start, &start, &pole);
    let weights = vec![1.0; g.len()];
    for _ in 0..20 {
        repel_pole(&mut x, &mut x0, &weights, &g, &window, &pole, RESPONSE);
    }
    let gap = |p: Vec3| glam::Vec2::new(p.x, p.z).length() - pole.radius;
    let nearest = (0..g.len()).map(|i| gap(x.get(i))).fold(f32::MAX, f32::min);
    // Out to the offset (the middle column's points sat right in front of the axis)...
    assert!(nearest > 0.0019, "nearest point {nearest} m off the pole");
    // ...and no further: the pushed points did not fly off.
    let middle = gap(x.get(g.index(1, 1)));
    assert!(middle < 0.0025, "the middle point went {middle} m out");
    // The sub-step began 1 mm in: that part of the push moved its start too (no speed).
    let moved = x.get(g.index(1, 1)).z - x0.get(g.index(1, 1)).z;
    assert!(moved.abs() < 1e-5, "{moved}");
}
