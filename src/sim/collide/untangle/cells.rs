//! The grid's cells as untangling reads them: normals, boxes, edges, and the signed-volume
//! test of an edge through a triangle.
use super::*;

/// A point's structural and shear springs, as grid offsets.
pub(super) const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
];

/// Whether segment `ab` passes inside the pole (by more than rounding).
pub(super) fn through_pole(a: Vec3, b: Vec3, pole: &PoleCapsule) -> bool {
    nearest_to_axis(a, b, pole).is_some_and(|(_, off)| off.length() < pole.radius * 0.999)
}

/// The unit normals of the two triangles of the cell with top-left corner `q`.
pub(super) fn cell_normals(nx: usize, x: &Points, q: usize) -> [Vec3; 2] {
    cell_triangles(nx, q).map(|tri| {
        let c = x.get_n(tri);
        (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero()
    })
}

/// Whether cells `(ia, ja)` and `(ib, jb)` (column, row) share a corner, and the block of
/// cells round both (the two, or for cells that share only a corner the four round it)
/// turns so little that it cannot meet itself: the broad phase's test for touching patches
/// ([`CONE_LIMIT`]), made on the cells. It spares the crossing tests of neighbouring cells,
/// nine in ten of those a curved patch paired with itself or its neighbour asks for. The
/// block's normals must all lie within the limit of their sum.
pub(super) fn gently_curved(
    nx: usize,
    x: &Points,
    ((ia, ja), (ib, jb)): ((usize, usize), (usize, usize)),
    call: u32,
    normals: &mut [[Vec3; 2]],
    seen: &mut [u32],
) -> bool {
    let across = nx - 1;
    if ia.abs_diff(ib) > 1 || ja.abs_diff(jb) > 1 {
        return false;
    }
    let block = [(ia, ja), (ib, jb), (ia, jb), (ib, ja)];
    // Cells that share a side give the block's two other entries as themselves again.
    let mut all = [Vec3::ZERO; 8];
    for (k, &(i, j)) in block.iter().enumerate() {
        let c = j * across + i;
        if seen[c] != call {
            normals[c] = cell_normals(nx, x, j * nx + i);
            seen[c] = call;
        }
        [all[2 * k], all[2 * k + 1]] = normals[c];
    }
    // Each normal within the limit of the sum's direction, without a square root: its dot
    // with the sum at least cos(limit) times the sum's length.
    let sum = all.iter().copied().sum::<Vec3>();
    let least = CONE_LIMIT.cos() * CONE_LIMIT.cos() * sum.length_squared();
    sum != Vec3::ZERO
        && all.iter().all(|n| {
            let d = n.dot(sum);
            d > 0.0 && d * d >= least
        })
}

/// The box over the four corners of the cell with top-left corner `q`.
pub(super) fn cell_box(nx: usize, x: &Points, q: usize) -> (Vec3, Vec3) {
    let c = x.get_n([q, q + 1, q + nx, q + nx + 1]);
    (
        c[0].min(c[1]).min(c[2]).min(c[3]),
        c[0].max(c[1]).max(c[2]).max(c[3]),
    )
}

/// The edges of cell `qa` against the triangles of cell `qb`: pushes the points of each
/// pair that crosses at `x` but not at `start`.
pub(super) fn new_crossings(
    nx: usize,
    x: &Points,
    start: &Points,
    qa: usize,
    qb: usize,
    found: &mut Vec<[u32; 5]>,
) {
    for tri in cell_triangles(nx, qb) {
        let corners = x.get_n(tri);
        let (lo, hi) = (
            corners[0].min(corners[1]).min(corners[2]),
            corners[0].max(corners[1]).max(corners[2]),
        );
        for [p, q] in cell_edges(nx, qa) {
            if tri.contains(&p) || tri.contains(&q) {
                continue;
            }
            let (a, b) = (x.get(p), x.get(q));
            if a.max(b).cmplt(lo).any() || a.min(b).cmpgt(hi).any() {
                continue;
            }
            if crosses(a, b, corners) && !crosses(start.get(p), start.get(q), start.get_n(tri)) {
                found.push([p, q, tri[0], tri[1], tri[2]].map(|k| k as u32));
            }
        }
    }
}

/// Six times the signed volume of the tetrahedron `abcd`.
pub(super) fn volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

/// Whether segment `pq` meets triangle `abc` (touching counts, lying in its plane does
/// not): its ends on opposite sides of the plane, and the line through it on the same side
/// of all three of the triangle's edges.
pub(super) fn crosses(p: Vec3, q: Vec3, tri: [Vec3; 3]) -> bool {
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let (vp, vq) = (volume(a, b, c, p), volume(a, b, c, q));
    if (vp > 0.0 && vq > 0.0) || (vp < 0.0 && vq < 0.0) || (vp == 0.0 && vq == 0.0) {
        return false;
    }
    let sides = [volume(p, q, a, b), volume(p, q, b, c), volume(p, q, c, a)];
    sides.iter().all(|&v| v >= 0.0) || sides.iter().all(|&v| v <= 0.0)
}
