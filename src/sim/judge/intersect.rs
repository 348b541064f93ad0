//! Independent judges of the collision stages: exact edge–triangle intersections of the cloth
//! with itself, and cloth edges through the pole. They share no code with the contact
//! stages, so they can tell whether those work.

use crate::sim::collide::PoleCapsule;
use crate::sim::mesh::cloth::ClothGrid;
use glam::{DVec3, Vec3};

/// Share of the largest possible volume below which a segment and a triangle count as
/// coplanar: f64 rounding of f32 input, not geometry.
const COPLANAR: f64 = 1.0e-9;

/// Whether segment `pq` meets triangle `abc` (touching counts; coplanar pairs, which no
/// motion of the cloth makes, do not).
///
/// The segment's crossing of the triangle's plane is found from the ends' signed volumes,
/// then tested against the triangle in the plane's best-conditioned projection: nearly
/// coplanar pairs (cloth lying flat on the ground) stay reliable.
pub fn segment_hits_triangle(p: Vec3, q: Vec3, tri: [Vec3; 3]) -> bool {
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let normal = (b - a).cross(c - a);
    let (sp, sq) = (normal.dot(p - a), normal.dot(q - a));
    let scale = normal.length() * (q - p).length();
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) || sp.abs() + sq.abs() <= COPLANAR * scale {
        return false;
    }
    let hit = p + (q - p) * (sp / (sp - sq));
    // Drop the normal's largest axis and test in the other two.
    let m = normal.abs();
    let (u, v) = if m.x >= m.y && m.x >= m.z {
        (1, 2)
    } else if m.y >= m.z {
        (2, 0)
    } else {
        (0, 1)
    };
    let flat = |w: DVec3| glam::DVec2::new(w[u], w[v]);
    let (h, a, b, c) = (flat(hit), flat(a), flat(b), flat(c));
    let e = [
        (b - a).perp_dot(h - a),
        (c - b).perp_dot(h - b),
        (a - c).perp_dot(h - c),
    ];
    e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0)
}

/// Most grid cells a box may cover before it is tested against everything instead.
const MAX_CELLS: i64 = 64;

/// The grid cells `[lo, hi]` covers at cell size `size`, or `None` past [`MAX_CELLS`].
fn cells(lo: Vec3, hi: Vec3, size: f32) -> Option<(glam::I64Vec3, glam::I64Vec3)> {
    let a = (lo / size).floor().as_i64vec3();
    let b = (hi / size).floor().as_i64vec3();
    let n = (b - a + 1).max(glam::I64Vec3::ONE);
    (n.x.saturating_mul(n.y).saturating_mul(n.z) <= MAX_CELLS).then_some((a, b))
}

fn cell_key(c: glam::I64Vec3) -> u64 {
    // Wrapping mix of the three cell coordinates; collisions only cost extra box tests.
    (c.x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c.y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c.z as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
}

/// How many pairs of a triangle edge and a triangle that shares no point with it intersect.
///
/// Every pair is tested exactly (up to f64 rounding), pruned only by bounding boxes found
/// through a uniform grid of the median triangle's size; boxes too big for the grid
/// are tested against all others. It shares nothing with the collision stages, so it can
/// judge them.
pub fn self_intersections(grid: &ClothGrid, positions: &[Vec3]) -> u32 {
    intersecting_pairs(grid, positions).len() as u32
}

/// The intersecting pairs [`self_intersections`] counts, as (edge index in `grid.edges`,
/// triangle index), in a fixed order.
pub fn intersecting_pairs(grid: &ClothGrid, positions: &[Vec3]) -> Vec<(u32, u32)> {
    let tris = &grid.triangles;
    let mut pairs = Vec::new();
    if tris.is_empty() {
        return pairs;
    }
    let boxes: Vec<(Vec3, Vec3)> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    let size = median_size(&boxes);
    let (entries, big) = bin_triangles(&boxes, size);
    let is_big = {
        let mut v = vec![false; tris.len()];
        big.iter().for_each(|&t| v[t as usize] = true);
        v
    };
    let test = |[a, b]: [u32; 2], t: u32| -> bool {
        let (p, q) = (positions[a as usize], positions[b as usize]);
        let (tlo, thi) = boxes[t as usize];
        if thi.cmplt(p.min(q)).any() || tlo.cmpgt(p.max(q)).any() {
            return false;
        }
        let tri = tris[t as usize];
        !tri.contains(&a)
            && !tri.contains(&b)
            && segment_hits_triangle(p, q, tri.map(|i| positions[i as usize]))
    };
    // Each triangle is seen once per edge: `seen[t]` holds the last edge that tested it.
    let mut seen = vec![u32::MAX; tris.len()];
    for (k, &edge) in grid.edges.iter().enumerate() {
        let (p, q) = (positions[edge[0] as usize], positions[edge[1] as usize]);
        match cells(p.min(q), p.max(q), size) {
            Some((a, b)) => for_each_cell(a, b, |key| {
                let from = entries.partition_point(|e| e.0 < key);
                for &(_, t) in entries[from..].iter().take_while(|e| e.0 == key) {
                    if seen[t as usize] != k as u32 {
                        seen[t as usize] = k as u32;
                        if test(edge, t) {
                            pairs.push((k as u32, t));
                        }
                    }
                }
            }),
            None => pairs.extend(
                (0..tris.len() as u32)
                    .filter(|&t| !is_big[t as usize] && test(edge, t))
                    .map(|t| (k as u32, t)),
            ),
        }
    }
    for &t in &big {
        pairs.extend(
            (0..grid.edges.len() as u32)
                .filter(|&k| test(grid.edges[k as usize], t))
                .map(|k| (k, t)),
        );
    }
    pairs
}

/// The median of the boxes' largest sides (1 when that is zero or not finite): the grid's
/// cell size.
fn median_size(boxes: &[(Vec3, Vec3)]) -> f32 {
    let mut sizes: Vec<f32> = boxes.iter().map(|(l, h)| (*h - *l).max_element()).collect();
    let mid = sizes.len() / 2;
    let size = *sizes.select_nth_unstable_by(mid, f32::total_cmp).1;
    if size.is_finite() && size > 0.0 {
        size
    } else {
        1.0
    }
}

/// The triangles by grid cell, as (cell key, triangle) sorted by key, and those whose boxes
/// are too big for the grid.
fn bin_triangles(boxes: &[(Vec3, Vec3)], size: f32) -> (Vec<(u64, u32)>, Vec<u32>) {
    let (mut entries, mut big) = (Vec::new(), Vec::new());
    for (t, &(lo, hi)) in boxes.iter().enumerate() {
        match cells(lo, hi, size) {
            Some((a, b)) => for_each_cell(a, b, |key| entries.push((key, t as u32))),
            None => big.push(t as u32),
        }
    }
    entries.sort_unstable();
    (entries, big)
}

/// Call `f` with the key of every cell from `a` to `b`, z, then y, then x outermost first.
fn for_each_cell(a: glam::I64Vec3, b: glam::I64Vec3, mut f: impl FnMut(u64)) {
    for z in a.z..=b.z {
        for y in a.y..=b.y {
            for x in a.x..=b.x {
                f(cell_key(glam::I64Vec3::new(x, y, z)));
            }
        }
    }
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
