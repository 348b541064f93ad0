//! Independent judges of the collision stages: exact edge–triangle intersections of the cloth
//! with itself, and cloth edges through the pole. They share no code with the contact
//! stages, so they can tell whether those work.

use super::cloth::ClothGrid;
use super::contact::PoleCapsule;
use glam::{DVec3, Vec3};

/// Every edge of these triangles once, as point pairs with `a < b` (for the grid: the rows,
/// the columns and each cell's diagonal).
pub fn edges_of(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Signed volume of the tetrahedron (a, b, c, d), times 6, in f64.
fn orient(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

/// Share of the largest possible volume below which a segment and a triangle count as
/// coplanar: f64 rounding of f32 input, not geometry.
const COPLANAR: f64 = 1.0e-9;

/// Whether segment `pq` meets triangle `abc` (touching counts; coplanar pairs, which no
/// motion of the cloth makes, do not).
pub fn segment_hits_triangle(p: Vec3, q: Vec3, tri: [Vec3; 3]) -> bool {
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let (sp, sq) = (orient(a, b, c, p), orient(a, b, c, q));
    let scale = (b - a).cross(c - a).length() * (q - p).length();
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) || sp.abs() + sq.abs() <= COPLANAR * scale {
        return false;
    }
    let e = [orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a)];
    e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0)
}

/// How many pairs of a triangle edge and a triangle that shares no point with it intersect.
///
/// Brute force over all pairs, pruned only by bounding boxes sorted along the widest axis:
/// exact up to f64 rounding, and blind to how the solver keeps layers apart.
pub fn self_intersections(grid: &ClothGrid, positions: &[Vec3]) -> u32 {
    let tris = &grid.triangles;
    let boxes: Vec<(Vec3, Vec3)> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), &p| (l.min(p), h.max(p)),
    );
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mut order: Vec<u32> = (0..tris.len() as u32).collect();
    order.sort_by(|&a, &b| boxes[a as usize].0[axis].total_cmp(&boxes[b as usize].0[axis]));
    let starts: Vec<f32> = order.iter().map(|&t| boxes[t as usize].0[axis]).collect();
    let widest = boxes
        .iter()
        .map(|(l, h)| h[axis] - l[axis])
        .fold(0.0f32, f32::max);
    let mut count = 0u32;
    for &[a, b] in &grid.edges {
        let (p, q) = (positions[a as usize], positions[b as usize]);
        let (elo, ehi) = (p.min(q), p.max(q));
        let first = starts.partition_point(|&s| s < elo[axis] - widest);
        for &t in &order[first..] {
            let (tlo, thi) = boxes[t as usize];
            if tlo[axis] > ehi[axis] {
                break;
            }
            if thi.cmplt(elo).any() || tlo.cmpgt(ehi).any() {
                continue;
            }
            let tri = tris[t as usize];
            if tri.contains(&a) || tri.contains(&b) {
                continue;
            }
            count += segment_hits_triangle(p, q, tri.map(|i| positions[i as usize])) as u32;
        }
    }
    count
}

/// Share of the radius an edge may come inside the pole before it counts as crossing (the
/// contact stage leaves edges on the surface, give or take rounding).
pub const POLE_CROSSING_TOLERANCE: f32 = 0.01;

/// Whether segment `pq` passes through the pole's solid: the cylinder of its radius about
/// the axis, between the foot and the top, shrunk by [`POLE_CROSSING_TOLERANCE`].
pub fn segment_crosses_pole(p: Vec3, q: Vec3, pole: &PoleCapsule) -> bool {
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let foot = pole.foot.as_dvec3();
    let top = foot.y + f64::from(pole.length);
    let r = f64::from(pole.radius * (1.0 - POLE_CROSSING_TOLERANCE));
    let d = q - p;
    // The part of the segment within the pole's height: t in [t0, t1].
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    if d.y.abs() < 1e-15 {
        if p.y < foot.y || p.y > top {
            return false;
        }
    } else {
        let (ta, tb) = ((foot.y - p.y) / d.y, (top - p.y) / d.y);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return false;
        }
    }
    // Horizontal distance to the axis is smallest at t*, clamped into [t0, t1].
    let (px, pz) = (p.x - foot.x, p.z - foot.z);
    let dd = d.x * d.x + d.z * d.z;
    let t = if dd > 0.0 {
        (-(px * d.x + pz * d.z) / dd).clamp(t0, t1)
    } else {
        t0
    };
    let (x, z) = (px + t * d.x, pz + t * d.z);
    x * x + z * z < r * r
}

/// How many cloth edges pass through the pole.
pub fn pole_crossings(grid: &ClothGrid, positions: &[Vec3], pole: &PoleCapsule) -> u32 {
    grid.edges
        .iter()
        .filter(|[a, b]| segment_crosses_pole(positions[*a as usize], positions[*b as usize], pole))
        .count() as u32
}
