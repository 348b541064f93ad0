//! The narrow phase: each point against the triangles of the other patch near it, held on
//! the side it started on at the thickness, with friction between the layers.
use super::*;

/// Which side of the triangle (as it was at the sub-step's start, corners `c0`) the point
/// started on, as a sign against today's normal `n`, and how far from it. A point that came from
/// beyond the triangle's edges cannot have crossed it: it keeps the side `d1` says, at the
/// thickness `t`.
pub(super) fn start_side(start: Vec3, c0: [Vec3; 3], n: Vec3, d1: f32, t: f32) -> (f32, f32) {
    let here = if d1 < 0.0 { -1.0 } else { 1.0 };
    match project(start, c0) {
        Some((b0, n0)) if inside(b0) => {
            let b0 = clamp_bary(b0);
            let q0 = c0[0] * b0[0] + c0[1] * b0[1] + c0[2] * b0[2];
            let d0 = (start - q0).dot(n0);
            if d0.abs() > 1.0e-9 {
                (d0.signum() * n0.dot(n).signum(), d0.abs())
            } else {
                (here, 0.0)
            }
        }
        _ => (here, t),
    }
}

/// One point–triangle contact once resolved: where on the triangle, the push's direction,
/// its depth and the pair's summed inverse weights.
pub(super) struct Touch {
    pub(super) bary: [f32; 3],
    pub(super) normal: Vec3,
    pub(super) depth: f32,
    pub(super) denom: f32,
}

/// Coulomb friction: the sliding of `p` over the triangle this sub-step, cut by μ · depth.
pub(super) fn rub(
    x: &mut Points,
    x0: &Points,
    weights: &[f32],
    p: usize,
    tri: [usize; 3],
    touch: &Touch,
    contact: SelfContact,
) {
    let Touch {
        bary,
        normal,
        depth,
        denom,
    } = *touch;
    let wp = contact.weight(weights, p);
    let wt = tri.map(|k| contact.weight(weights, k));
    let slide = (x.get(p) - x0.get(p))
        - tri
            .iter()
            .zip(bary)
            .map(|(&k, u)| (x.get(k) - x0.get(k)) * u)
            .sum::<Vec3>();
    let tangential = slide - normal * slide.dot(normal);
    let len = tangential.length();
    if len > 0.0 {
        let cut = (contact.friction * depth / len).min(1.0);
        let mu = cut / denom;
        x.set(p, x.get(p) - tangential * (wp * mu));
        for (c, &k) in tri.iter().enumerate() {
            x.set(k, x.get(k) + tangential * (wt[c] * bary[c] * mu));
        }
    }
}

/// `acos` to within 1e-4 rad (Abramowitz and Stegun 4.4.45), a tenth of the library's
/// cost: cones need no more.
pub(super) fn fast_acos(x: f32) -> f32 {
    let a = least(x.abs(), 1.0);
    let r =
        (1.0 - a).sqrt() * (1.570_728_8 + a * (-0.212_114_4 + a * (0.074_261 - 0.018_729_3 * a)));
    if x >= 0.0 {
        r
    } else {
        std::f32::consts::PI - r
    }
}

/// The cloth as the narrow phase sees it: the grid's size, the positions now and at the
/// sub-step's start, the held points and the contact's knobs.
pub(super) struct Layers<'a> {
    pub(super) nx: usize,
    pub(super) ny: usize,
    pub(super) x: &'a mut Points,
    pub(super) x0: &'a mut Points,
    pub(super) weights: &'a [f32],
    pub(super) contact: SelfContact,
}

/// The points of patch `from` against the triangles of patch `to` (indices into the
/// patches).
pub(super) fn narrow_phase(
    cloth: &mut Layers,
    from: usize,
    to: usize,
    scratch: &mut CollisionScratch,
    counts: &mut CollisionCounts,
) {
    let (nx, ny, weights, contact) = (cloth.nx, cloth.ny, cloth.weights, cloth.contact);
    let (x, x0) = (&mut *cloth.x, &mut *cloth.x0);
    let (patch_from, patch_to) = (scratch.patches[from], scratch.patches[to]);
    let (to_lo, to_hi) = (patch_to.lo, patch_to.hi);
    let grow = Vec3::splat(contact.thickness);
    let paths = &mut scratch.paths;
    // The source's points whose paths meet the target's box, and the box round them grown
    // by the thickness once more: contacts in this call move a point by about that at most.
    let meet = paths
        .patch_lanes(from, &patch_from)
        .points
        .meeting(to_lo, to_hi);
    if meet == 0 {
        return;
    }
    let (hull_lo, hull_hi) = paths.lanes[from].points.union(meet);
    if hull_lo.x > hull_hi.x {
        return;
    }
    let (hull_lo, hull_hi) = (hull_lo - grow, hull_hi + grow);
    // The target's cells as they are now (contacts in this call do not move them here),
    // and those whose swept boxes (grown by the thickness) meet that box.
    let cells = paths.patch_lanes(to, &patch_to).cells;
    let near = cells.meeting(hull_lo, hull_hi);
    if near == 0 {
        return;
    }
    let (i0, j0) = (patch_from.c0.0, patch_from.c0.1);
    let width = owned(patch_from.c0.0, patch_from.c1.0, nx - 1).len();
    let mut todo = meet;
    while todo != 0 {
        let k = todo.trailing_zeros() as usize;
        todo &= todo - 1;
        let (i, j) = (i0 + k % width, j0 + k / width);
        let p = j * nx + i;
        let [plo, phi] = paths.point[p];
        let mut hits = cells.meeting(plo, phi) & near;
        let mut moved_any = false;
        while hits != 0 {
            let c = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let (ci, cj) = (cells.at[c].0 as usize, cells.at[c].1 as usize);
            // Cells with a corner within one point of p are its own neighbourhood
            // (pushing those apart fights the springs and pumps energy in).
            if ci + 2 >= i && ci <= i + 1 && cj + 2 >= j && cj <= j + 1 {
                continue;
            }
            let q = cj * nx + ci;
            for tri in cell_triangles(nx, q) {
                counts.candidates += 1;
                if point_triangle(x, x0, weights, contact, p, tri) {
                    counts.contacts += 1;
                    paths.moved((nx, ny), x, x0, [p, tri[0], tri[1], tri[2]]);
                    moved_any = true;
                }
            }
        }
        if moved_any {
            // The later points are taken where their paths now are.
            let later = u32::MAX.checked_shl(k as u32 + 1).unwrap_or(0);
            todo = paths.lanes[from].points.meeting(to_lo, to_hi) & later;
        }
    }
}

/// Barycentric coordinates of `p`'s projection on the plane of `tri`, and its normal; `None`
/// for a degenerate triangle.
pub(super) fn project(p: Vec3, [a, b, c]: [Vec3; 3]) -> Option<([f32; 3], Vec3)> {
    let (e0, e1) = (b - a, c - a);
    let n = e0.cross(e1);
    let area2 = n.length_squared();
    if area2 <= 1.0e-20 {
        return None;
    }
    let d = p - a;
    let v = d.cross(e1).dot(n) / area2;
    let w = e0.cross(d).dot(n) / area2;
    Some(([1.0 - v - w, v, w], n / area2.sqrt()))
}

pub(super) fn inside(bary: [f32; 3]) -> bool {
    bary.iter().all(|&u| u >= -BARY_SLACK)
}

/// Hold point `p` off triangle `tri` by the thickness on the side it started on, with
/// friction. Returns whether anything moved.
pub(super) fn point_triangle(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    contact: SelfContact,
    p: usize,
    tri: [usize; 3],
) -> bool {
    let pos = x.get(p);
    let corners = x.get_n(tri);
    let Some((bary, n)) = project(pos, corners) else {
        return false;
    };
    if !inside(bary) {
        return false;
    }
    let bary = clamp_bary(bary);
    let q = corners[0] * bary[0] + corners[1] * bary[1] + corners[2] * bary[2];
    let d1 = (pos - q).dot(n);
    let t = contact.thickness;
    let (start, c0) = (x0.get(p), x0.get_n(tri));
    let (side, d0) = start_side(start, c0, n, d1, t);
    let depth = t - side * d1;
    if depth <= 0.0 {
        return false;
    }
    if side * d1 < 0.0 {
        // On the other side now. A real crossing needs the point to have moved that far
        // against the triangle; a triangle that merely turned over (crumpling cloth) must
        // not fling the point through it.
        let rel = (pos - start) - (q - (c0[0] * bary[0] + c0[1] * bary[1] + c0[2] * bary[2]));
        if d0 - side * d1 > CROSSING_SLACK * rel.length() + t {
            return false;
        }
    }
    let wp = contact.weight(weights, p);
    let wt = tri.map(|k| contact.weight(weights, k));
    let denom =
        wp + wt[0] * bary[0] * bary[0] + wt[1] * bary[1] * bary[1] + wt[2] * bary[2] * bary[2];
    if denom <= 0.0 {
        return false;
    }
    let normal = n * side;
    let lambda = depth / denom;
    // Overlap already there at the start is taken out of x0 as well: no speed from it.
    let old = (t - d0).clamp(0.0, depth) / depth;
    let shift = |k: usize, delta: Vec3, x: &mut Points, x0: &mut Points| {
        x.set(k, x.get(k) + delta);
        if old > 0.0 {
            x0.set(k, x0.get(k) + delta * old);
        }
    };
    shift(p, normal * (wp * lambda), x, x0);
    for (c, &k) in tri.iter().enumerate() {
        shift(k, -normal * (wt[c] * bary[c] * lambda), x, x0);
    }
    if contact.friction > 0.0 {
        let touch = Touch {
            bary,
            normal,
            depth,
            denom,
        };
        rub(x, x0, weights, p, tri, &touch, contact);
    }
    true
}

pub(super) fn clamp_bary(b: [f32; 3]) -> [f32; 3] {
    let c = b.map(|u| u.max(0.0));
    let s = c[0] + c[1] + c[2];
    if s > 0.0 {
        c.map(|u| u / s)
    } else {
        [1.0 / 3.0; 3]
    }
}
