//! Direct tests of parts that the whole-frame tests only reach indirectly: tethers, the wind,
//! picking, the cloth's normals and the swept pole contact.

use drape::model::camera::{pick_triangle, OrbitCamera};
use drape::render::mesh::cloth_vertices;
use drape::sim::testing::wind_at;
use drape::sim::testing::Points;
use drape::sim::testing::{resolve_contacts, resolve_contacts_gripping, PoleCapsule};
use drape::sim::testing::{tether, Exec};
use drape::sim::ClothGrid;
use drape::sim::{Attachment, Params};
use glam::{Vec2, Vec3};

fn points(v: &[Vec3]) -> Points {
    let mut p = Points::default();
    p.load(v);
    p
}

fn grid(nx: usize, ny: usize, attachment: Attachment) -> ClothGrid {
    ClothGrid::new(&Params {
        nx,
        ny,
        attachment,
        ..Params::default()
    })
}

#[test]
fn tethers_pull_every_point_back_within_its_reach_and_no_further() {
    let tau = 0.1;
    for attachment in [Attachment::Corners, Attachment::Edge] {
        let g = grid(7, 5, attachment);
        let rest = g.rest_positions.clone();
        // Everything but S pulled 2 m down and 1 m out: every tether is over its reach.
        let mut pulled = rest.clone();
        for (i, p) in pulled.iter_mut().enumerate() {
            if !g.attached.contains(&(i as u32)) {
                *p += Vec3::new(1.0, -2.0, 0.0);
            }
        }
        let mut weights = vec![1.0; g.len()];
        for &s in &g.attached {
            weights[s as usize] = 0.0;
        }
        let mut x = points(&pulled);
        let moved = tether(&Exec::serial(), &g, &mut x, &weights, tau);
        // Bands of rows on two threads give the same points.
        let mut banded = points(&pulled);
        let two = Exec::for_mesh(2, g.len());
        assert_eq!(tether(&two, &g, &mut banded, &weights, tau), moved);
        assert!(
            banded == x,
            "{attachment:?}: two threads moved points differently"
        );
        let x = x.to_vec3();
        // Each point was over its first tether's reach; with two anchors (the corners) the
        // first pull can bring it within the second's.
        let free = g.len() - g.attached.len();
        assert!(
            (free..=g.tethers.len()).contains(&moved),
            "{attachment:?}: {moved} moves for {free} points"
        );
        // Tethers act one after the other: each point ends within the reach of its last one,
        // and nearer every anchor than it was.
        for (k, &(p, s, d)) in g.tethers.iter().enumerate() {
            let (p, s) = (p as usize, s as usize);
            let reach = x[p].distance(x[s]);
            let last = g.tethers[k + 1..].iter().all(|t| t.0 as usize != p);
            if last {
                assert!(
                    reach <= (1.0 + tau) * d * (1.0 + 1e-5),
                    "{attachment:?}: point {p} at {reach} from {s}, reach {}",
                    (1.0 + tau) * d
                );
            }
            assert!(reach < pulled[p].distance(pulled[s]), "{p} came nearer {s}");
        }
        for &s in &g.attached {
            assert_eq!(x[s as usize], rest[s as usize], "the anchors stay");
        }
        // With one anchor per point (the whole edge), each lands on its sphere exactly, on
        // the line from its anchor.
        if attachment == Attachment::Edge {
            for &(p, s, d) in &g.tethers {
                let (p, s) = (p as usize, s as usize);
                let reach = x[p].distance(x[s]);
                assert!((reach - (1.0 + tau) * d).abs() < 1e-5, "{p}: {reach}");
                let along = (x[p] - x[s])
                    .normalize()
                    .dot((pulled[p] - x[s]).normalize());
                assert!(along > 1.0 - 1e-5, "{p} moved along the tether: {along}");
            }
        }
        // A cloth at rest is left alone.
        let mut at_rest = points(&rest);
        assert_eq!(tether(&Exec::serial(), &g, &mut at_rest, &weights, tau), 0);
        assert_eq!(at_rest.to_vec3(), rest);
    }
}

#[test]
fn the_wind_stays_within_its_gusts_and_depends_only_on_its_seed() {
    let p = Params {
        wind_speed: 6.0,
        wind_gust: 0.3,
        wind_direction: 10.0,
        ..Params::default()
    };
    let (mut slowest, mut fastest) = (f32::MAX, 0.0f32);
    for k in 0..3000 {
        let t = k as f32 * 0.01;
        let w = wind_at(&p, t);
        assert_eq!(w.y, 0.0, "horizontal");
        let speed = w.length();
        assert!(
            (6.0 * 0.7 - 1e-4..=6.0 * 1.3 + 1e-4).contains(&speed),
            "t {t}: {speed} m/s outside 6 ± 30 %"
        );
        (slowest, fastest) = (slowest.min(speed), fastest.max(speed));
        assert_eq!(w, wind_at(&p, t), "the same time gives the same wind");
    }
    assert!(
        fastest - slowest > 1.0,
        "it gusts: {slowest}..{fastest} m/s"
    );
    let other_seed = Params {
        wind_seed: 2,
        ..p.clone()
    };
    assert_ne!(
        wind_at(&p, 3.0),
        wind_at(&other_seed, 3.0),
        "the seed sets the gusts"
    );
    let steady = Params {
        wind_gust: 0.0,
        ..p.clone()
    };
    let heading = 10f32.to_radians();
    let expected = Vec3::new(heading.cos(), 0.0, -heading.sin()) * 6.0;
    for t in [0.0, 1.7, 20.0] {
        assert!(
            (wind_at(&steady, t) - expected).length() < 1e-5,
            "steady at {t}"
        );
    }
    let still = Params {
        wind_speed: 0.0,
        ..p
    };
    assert_eq!(wind_at(&still, 5.0), Vec3::ZERO);
}

#[test]
fn a_pick_ray_through_a_projected_point_passes_through_it() {
    let camera = OrbitCamera::default();
    let size = Vec2::new(800.0, 600.0);
    for world in [
        Vec3::new(0.5, 1.8, 0.0),
        Vec3::new(0.0, 1.0, 0.3),
        Vec3::new(1.0, 2.2, -0.2),
    ] {
        let pixel = camera.project(world, size).expect("in front of the camera");
        let ray = camera.pick_ray(pixel, size);
        assert!((ray.direction.length() - 1.0).abs() < 1e-5);
        let t = (world - ray.origin).dot(ray.direction);
        let miss = ray.at(t).distance(world);
        assert!(miss < 1e-3, "{world}: the ray passes {miss} m away");
    }
    // The centre of the viewport looks at the camera's target.
    let ray = camera.pick_ray(size * 0.5, size);
    let t = (camera.target - ray.origin).dot(ray.direction);
    assert!(ray.at(t).distance(camera.target) < 1e-3);
}

#[test]
fn the_triangle_pick_finds_the_nearest_hit_and_where_on_it() {
    // Two unit right triangles facing the ray, at z = 0 and z = −1; the ray comes down −z.
    let positions = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(0.0, 1.0, -1.0),
    ];
    // The far one first, so the nearest must win on distance, not order.
    let triangles = [[3, 4, 5], [0, 1, 2]];
    let ray = drape::model::camera::Ray {
        origin: Vec3::new(0.25, 0.5, 2.0),
        direction: Vec3::NEG_Z,
    };
    let (t, tri, u, v) = pick_triangle(&ray, &positions, &triangles).expect("a hit");
    assert_eq!(tri, 1, "the near triangle");
    assert!((t - 2.0).abs() < 1e-6, "distance {t}");
    assert!(
        (u - 0.25).abs() < 1e-6 && (v - 0.5).abs() < 1e-6,
        "({u}, {v})"
    );
    // Outside the triangles, and behind the ray's origin: no hit.
    let beside = drape::model::camera::Ray {
        origin: Vec3::new(0.8, 0.8, 2.0),
        direction: Vec3::NEG_Z,
    };
    assert!(pick_triangle(&beside, &positions, &triangles).is_none());
    let away = drape::model::camera::Ray {
        origin: Vec3::new(0.25, 0.5, 2.0),
        direction: Vec3::Z,
    };
    assert!(pick_triangle(&away, &positions, &triangles).is_none());
}

#[test]
fn cloth_normals_are_unit_and_follow_the_surface() {
    let g = grid(6, 5, Attachment::Corners);
    // The flag laid flat in the xz plane (y = 0), then folded along a column: the normals
    // are ±y on the flat part and turn with the fold.
    let d = g.cell;
    let flat: Vec<Vec3> = (0..g.len())
        .map(|p| Vec3::new((p % g.nx) as f32 * d, 0.0, (p / g.nx) as f32 * d))
        .collect();
    let (mut vertices, mut normals) = (Vec::new(), Vec::new());
    cloth_vertices(&g, &flat, &mut vertices, &mut normals);
    let first = Vec3::from(vertices[0].normal);
    assert!((first.abs() - Vec3::Y).length() < 1e-5, "flat: {first}");
    for v in &vertices {
        let n = Vec3::from(v.normal);
        assert!(
            (n - first).length() < 1e-6,
            "one side for the whole flat sheet: {n}"
        );
        assert!(v.strain.abs() < 1e-6, "at rest: {}", v.strain);
    }
    // Column 5 raised two cells straight above column 4: the last cells stand vertical, so
    // its points' normals turn to ±x, and its row springs stretch to twice their length.
    let mut folded = flat.clone();
    for j in 0..g.ny {
        let p = j * g.nx + 5;
        folded[p] = Vec3::new(4.0 * d, 2.0 * d, j as f32 * d);
    }
    cloth_vertices(&g, &folded, &mut vertices, &mut normals);
    for v in &vertices {
        let n = Vec3::from(v.normal);
        assert!((n.length() - 1.0).abs() < 1e-5, "unit: {n}");
    }
    let edge = Vec3::from(vertices[5].normal);
    assert!(
        edge.x.abs() > 0.5,
        "the raised column turns its normal: {edge}"
    );
    assert!(
        (vertices[5].strain - 1.0).abs() < 1e-5,
        "its springs doubled: {}",
        vertices[5].strain
    );
}

#[test]
fn a_point_swept_across_the_pole_in_one_step_stops_on_its_side() {
    let pole = PoleCapsule {
        foot: Vec3::ZERO,
        length: 2.0,
        radius: 0.01,
    };
    // From 5 cm on −x to 5 cm on +x in one sub-step: both ends outside the pole, the path
    // through it. Held points and points passing beside the pole are left alone.
    let start = [
        Vec3::new(-0.05, 1.0, 0.0),
        Vec3::new(-0.05, 1.2, 0.0),
        Vec3::new(-0.05, 1.4, 0.05),
    ];
    let end = [
        Vec3::new(0.05, 1.0, 0.0),
        Vec3::new(0.05, 1.2, 0.0),
        Vec3::new(0.05, 1.4, 0.05),
    ];
    let mut x = points(&end);
    let moved = resolve_contacts(&mut x, &points(&start), &[1.0, 0.0, 1.0], -1.0, &pole);
    let x = x.to_vec3();
    assert_eq!(moved, 1, "only the free point through the pole");
    assert!(
        (x[0].x + 0.01).abs() < 1e-5 && x[0].z.abs() < 1e-6,
        "stopped where it met the pole, on its side: {}",
        x[0]
    );
    assert_eq!(x[0].y, 1.0, "height kept");
    assert_eq!(x[1], end[1], "a held point is not moved");
    assert_eq!(x[2], end[2], "a path beside the pole is not touched");
}

#[test]
fn ground_friction_cuts_a_slide_by_friction_times_depth() {
    let pole = PoleCapsule {
        foot: Vec3::new(5.0, 0.0, 5.0),
        length: 2.0,
        radius: 0.01,
    };
    // A point that slid 4 cm along the ground and sank 1 cm into it this sub-step.
    let start = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0)];
    let end = [Vec3::new(0.04, -0.01, 0.0), Vec3::new(0.001, -0.01, 0.0)];
    let mut paper = points(&end);
    resolve_contacts(&mut paper, &points(&start), &[1.0, 1.0], 0.0, &pole);
    let paper = paper.to_vec3();
    assert_eq!(
        paper[0],
        Vec3::new(0.04, 0.0, 0.0),
        "the paper's ground is frictionless"
    );
    let mut gripped = points(&end);
    resolve_contacts_gripping(&mut gripped, &points(&start), &[1.0, 1.0], 0.0, 0.5, &pole);
    let gripped = gripped.to_vec3();
    // μ · depth = 0.5 cm off the 4 cm slide; a 1 mm slide stops.
    assert!((gripped[0].x - 0.035).abs() < 1e-6, "{}", gripped[0]);
    assert_eq!(gripped[0].y, 0.0);
    assert_eq!(
        gripped[1],
        Vec3::ZERO,
        "static friction holds a small slide"
    );
}
