//! Contacts: cloth points never end below the ground plane or inside the pole's capsule.

use crate::sim::kernels::lanes::{simd_kernel, Points, Xyz};
use glam::Vec3;

/// The flagpole as a vertical capsule (segment from `foot` up `length`, with `radius`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoleCapsule {
    /// The bottom end of the pole's axis.
    pub foot: Vec3,
    /// Length of the axis, m.
    pub length: f32,
    /// Radius, m.
    pub radius: f32,
}

/// Push free points (`weights[i] > 0`) out of the ground (`y ≥ ground`) and out of the
/// pole capsule.
///
/// A point inside the pole leaves it on the side it was on at the start of the step
/// (`previous`), so cloth never tunnels through the pole to its far side. Returns how many
/// points were moved. Velocities are made consistent afterwards by the frame.
pub fn resolve_contacts(
    positions: &mut Points,
    previous: &Points,
    weights: &[f32],
    ground: f32,
    pole: &PoleCapsule,
) -> usize {
    resolve_contacts_gripping(positions, previous, weights, ground, 0.0, pole)
}

/// [`resolve_contacts`] with Coulomb friction `friction` on the ground: a point pushed back
/// up by `depth` loses up to `friction · depth` of its slide along the ground this sub-step,
/// so cloth lying on the ground grips it instead of sliding as on ice. 0 is the paper's.
pub fn resolve_contacts_gripping(
    positions: &mut Points,
    previous: &Points,
    weights: &[f32],
    ground: f32,
    friction: f32,
    pole: &PoleCapsule,
) -> usize {
    let top = pole.foot.y + pole.length;
    for_each_candidate(
        positions,
        previous,
        weights,
        ground,
        pole,
        |positions, i| {
            let mut touched = false;
            if positions.y[i] < ground {
                let depth = ground - positions.y[i];
                positions.y[i] = ground;
                if friction > 0.0 {
                    let (x, x0) = (positions.get(i), previous.get(i));
                    let slide = Vec3::new(x.x - x0.x, 0.0, x.z - x0.z);
                    positions.set(i, x - friction_cut(slide, depth, friction));
                }
                touched = true;
            }
            let y = positions.y[i];
            if y <= top && y >= pole.foot.y {
                let mut x = positions.get(i);
                if push_out_of_pole(&mut x, previous.get(i), pole) {
                    positions.set(i, x);
                    touched = true;
                }
            }
            touched
        },
    )
}

/// Run `contact` on every free point that may touch the ground or the pole (found in vector
/// batches); it returns whether it moved the point. Returns how many moved.
fn for_each_candidate(
    positions: &mut Points,
    previous: &Points,
    weights: &[f32],
    ground: f32,
    pole: &PoleCapsule,
    mut contact: impl FnMut(&mut Points, usize) -> bool,
) -> usize {
    let mut moved = 0;
    let n = positions.len();
    let mut flags = [0u32; CONTACT_CHUNK];
    let near = Reach {
        ground,
        foot: pole.foot,
        top: pole.foot.y + pole.length,
        radius: pole.radius,
    };
    for start in (0..n).step_by(CONTACT_CHUNK) {
        let end = (start + CONTACT_CHUNK).min(n);
        contact_candidates(
            positions.slice(start..end),
            previous.slice(start..end),
            &weights[start..end],
            near,
            &mut flags[..end - start],
        );
        for (k, _) in flags[..end - start]
            .iter()
            .enumerate()
            .filter(|(_, &f)| f != 0)
        {
            moved += contact(positions, start + k) as usize;
        }
    }
    moved
}

/// Points per batch of the contact pre-test.
const CONTACT_CHUNK: usize = 256;

/// What a point must come near to need the exact contact test.
#[derive(Debug, Clone, Copy)]
struct Reach {
    ground: f32,
    foot: Vec3,
    top: f32,
    radius: f32,
}

simd_kernel! {
    wide
    /// Flag the free points that are below the ground, or whose path since the step's start
    /// has a bounding box overlapping the pole's: only those need the exact test.
    fn contact_candidates(x: Xyz<'_>, x0: Xyz<'_>, w: &[f32], reach: Reach, flags: &mut [u32]) {
        let n = flags.len();
        let (px, py, pz) = (&x.x[..n], &x.y[..n], &x.z[..n]);
        let (qx, qz, w) = (&x0.x[..n], &x0.z[..n], &w[..n]);
        let r = reach.radius;
        for i in 0..n {
            let below = py[i] < reach.ground;
            let y = if below { reach.ground } else { py[i] };
            let in_height = y <= reach.top && y >= reach.foot.y;
            let (ax, bx) = (px[i] - reach.foot.x, qx[i] - reach.foot.x);
            let (az, bz) = (pz[i] - reach.foot.z, qz[i] - reach.foot.z);
            let apart = ax.min(bx) > r || ax.max(bx) < -r || az.min(bz) > r || az.max(bz) < -r;
            flags[i] = (w[i] > 0.0 && (below || (in_height && !apart))) as u32;
        }
    }
}

/// Keep `x` outside the pole's cylinder, testing the whole path from `x0` (swept), so a fast
/// point cannot jump across the pole in one step. Returns whether `x` moved.
pub(crate) fn push_out_of_pole(x: &mut Vec3, x0: Vec3, pole: &PoleCapsule) -> bool {
    let r = pole.radius;
    let p1 = glam::Vec2::new(x.x - pole.foot.x, x.z - pole.foot.z);
    let p0 = glam::Vec2::new(x0.x - pole.foot.x, x0.z - pole.foot.z);
    // A path whose bounding box misses the pole's square cannot touch it.
    if p0.min(p1).cmpgt(glam::Vec2::splat(r)).any() || p0.max(p1).cmplt(glam::Vec2::splat(-r)).any()
    {
        return false;
    }
    let d = p1 - p0;
    let a = d.length_squared();
    // Entry parameter of the segment p0 + t d into the circle |p| = r, if it enters.
    let entry = if p0.length_squared() >= r * r && a > 1.0e-14 {
        let b = p0.dot(d);
        let c = p0.length_squared() - r * r;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            (0.0..=1.0).contains(&t).then_some(t)
        } else {
            None
        }
    } else {
        None
    };
    let target = match entry {
        Some(t) => p0 + d * t,
        None if p1.length_squared() < r * r => {
            // Started inside (or barely moved): leave on the side it came from.
            let dir = [p0, p1, glam::Vec2::X]
                .into_iter()
                .find(|v| v.length_squared() > 1.0e-12)
                .map_or(glam::Vec2::X, |v| v.normalize());
            dir * r
        }
        None => return false,
    };
    x.x = pole.foot.x + target.x;
    x.z = pole.foot.z + target.y;
    true
}

/// Friction coefficients and motion of the solid contacts (`solid_pole`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolidContact {
    /// Friction of the cloth on the ground.
    pub ground_friction: f32,
    /// Friction of the cloth on the pole.
    pub pole_friction: f32,
    /// How far the pole moved this sub-step, m (friction acts on motion relative to it).
    pub pole_shift: Vec3,
    /// Horizontal distance from the axis beyond which both ends of an edge put it out of the
    /// pole's reach: the radius plus the longest edge, m.
    pub edge_reach: f32,
}

simd_kernel! {
    wide
    /// Flag the points whose path this sub-step comes within `reach` of the pole's axis
    /// (horizontally, by bounding box).
    fn near_axis(x: Xyz<'_>, x0: Xyz<'_>, foot: Vec3, reach: f32, flags: &mut [u32]) {
        let n = flags.len();
        let (px, pz, qx, qz) = (&x.x[..n], &x.z[..n], &x0.x[..n], &x0.z[..n]);
        for i in 0..n {
            let (ax, bx) = (px[i] - foot.x, qx[i] - foot.x);
            let (az, bz) = (pz[i] - foot.z, qz[i] - foot.z);
            let apart = ax.min(bx) > reach
                || ax.max(bx) < -reach
                || az.min(bz) > reach
                || az.max(bz) < -reach;
            flags[i] = (!apart) as u32;
        }
    }
}

/// Cut the sliding `slide` (motion relative to the surface, normal part removed) by Coulomb
/// friction `mu` for a push of `depth`: returns what to take off.
pub(crate) fn friction_cut(slide: Vec3, depth: f32, mu: f32) -> Vec3 {
    let len = slide.length();
    if len <= 0.0 || mu <= 0.0 {
        return Vec3::ZERO;
    }
    slide * (mu * depth / len).min(1.0)
}

/// Sweeps over the edges near the pole in a sub-step, at most.
const EDGE_SWEEPS: usize = 8;

/// Point `i` out of the ground and the solid pole, with friction on each (the first half of
/// [`resolve_solid_contacts`]); true when it moved.
fn solid_point(
    positions: &mut Points,
    previous: &Points,
    i: usize,
    ground: f32,
    pole: &PoleCapsule,
    solid: SolidContact,
) -> bool {
    let top = pole.foot.y + pole.length;
    let mut x = positions.get(i);
    let x0 = previous.get(i);
    let mut touched = false;
    if x.y < ground {
        let depth = ground - x.y;
        x.y = ground;
        let slide = Vec3::new(x.x - x0.x, 0.0, x.z - x0.z);
        x -= friction_cut(slide, depth, solid.ground_friction);
        touched = true;
    }
    if x.y <= top && x.y >= pole.foot.y {
        let before = x;
        if let Some(normal) = push_out_of_solid_pole(&mut x, x0, pole) {
            let depth = (x - before).length();
            let rel = x - x0 - solid.pole_shift;
            let slide = rel - normal * rel.dot(normal);
            x -= friction_cut(slide, depth, solid.pole_friction);
            // Nor into the ground: its slide may point up, out of the ground.
            x.y = x.y.max(before.y.min(ground));
            // Friction must not pull the point back into the pole.
            let back = glam::Vec2::new(x.x - pole.foot.x, x.z - pole.foot.z);
            if back.length() < pole.radius {
                let dir = back.normalize_or(glam::Vec2::new(normal.x, normal.z));
                x.x = pole.foot.x + dir.x * pole.radius;
                x.z = pole.foot.z + dir.y * pole.radius;
            }
            touched = true;
        }
    }
    if touched {
        positions.set(i, x);
    }
    touched
}

/// Contacts with a solid pole and a ground with friction: points as [`resolve_contacts`]
/// (swept), then every cloth edge held out of the pole's cylinder on the side it started
/// on, so no edge passes through the pole however fast either moves. Returns how many
/// points or edges were moved.
pub fn resolve_solid_contacts(
    positions: &mut Points,
    previous: &Points,
    weights: &[f32],
    edges: &[[u32; 2]],
    ground: f32,
    pole: &PoleCapsule,
    solid: SolidContact,
) -> usize {
    let mut moved = for_each_candidate(
        positions,
        previous,
        weights,
        ground,
        pole,
        |positions, i| solid_point(positions, previous, i, ground, pole, solid),
    );
    // Edges: only those with both ends near the axis can reach the pole.
    let n = positions.len();
    let mut near = vec![0u32; n];
    near_axis(
        positions.slice(0..n),
        previous.slice(0..n),
        pole.foot,
        solid.edge_reach,
        &mut near,
    );
    let mut close = Vec::new();
    let mut first = 0;
    for a in (0..n).filter(|&a| near[a] != 0) {
        first = first_edge_from(edges, first, a);
        for &[_, b] in edges[first..].iter().take_while(|e| e[0] as usize == a) {
            if near[b as usize] != 0 {
                close.push([a, b as usize]);
            }
        }
    }
    // Edges wrapped round the pole share points: a push on one can put its neighbour back
    // in, so sweep again while anything moves, each time only the edges with a point moved
    // since their last test. `near` now holds the sweep (from 2) a point last moved in.
    let mut pushed = vec![false; close.len()];
    for sweep in 2..EDGE_SWEEPS as u32 + 2 {
        let mut any = false;
        for (&[a, b], p) in close.iter().zip(&mut pushed) {
            if sweep > 2 && near[a] + 1 < sweep && near[b] + 1 < sweep {
                continue;
            }
            if pole_edge(positions, previous, weights, [a, b], (pole, ground), solid) {
                (near[a], near[b]) = (sweep, sweep);
                *p = true;
                any = true;
            }
        }
        if !any {
            break;
        }
    }
    moved += pushed.iter().filter(|&&p| p).count();
    moved
}

/// The first of `edges` (sorted by their first point) from `from` on whose first point is
/// `a` or later. It gallops from `from`: the points near the pole come in increasing order,
/// a few edges apart, and a binary search over all edges for each of them missed the cache
/// (a fifth of a hanging flag's frame with the settling passes).
fn first_edge_from(edges: &[[u32; 2]], from: usize, a: usize) -> usize {
    let (mut lo, mut hi, mut step) = (from, from, 1);
    while hi < edges.len() && (edges[hi][0] as usize) < a {
        lo = hi + 1;
        hi = from + step;
        step *= 2;
    }
    let hi = hi.min(edges.len());
    lo + edges[lo..hi].partition_point(|e| (e[0] as usize) < a)
}

/// Put a point inside the pole back on its surface, straight out from the axis on the side
/// it came from (so it can slide round the pole), or where its path entered if it went
/// right through. Returns the outward normal when it moved.
fn push_out_of_solid_pole(x: &mut Vec3, x0: Vec3, pole: &PoleCapsule) -> Option<Vec3> {
    let r = pole.radius;
    let p1 = glam::Vec2::new(x.x - pole.foot.x, x.z - pole.foot.z);
    let p0 = glam::Vec2::new(x0.x - pole.foot.x, x0.z - pole.foot.z);
    if p0.min(p1).cmpgt(glam::Vec2::splat(r)).any() || p0.max(p1).cmplt(glam::Vec2::splat(-r)).any()
    {
        return None;
    }
    let target = if p1.length_squared() < r * r {
        let dir = if p0.dot(p1) > 0.0 || p0.length_squared() < r * r {
            [p1, p0, glam::Vec2::X]
        } else {
            [p0, p1, glam::Vec2::X]
        }
        .into_iter()
        .find(|v| v.length_squared() > 1.0e-14)
        .map_or(glam::Vec2::X, |v| v.normalize());
        dir * r
    } else {
        // Outside now: only a path straight through the pole needs undoing.
        let d = p1 - p0;
        let a = d.length_squared();
        if a <= 1.0e-14 {
            return None;
        }
        let t = (-p0.dot(d) / a).clamp(0.0, 1.0);
        if (p0 + d * t).length_squared() >= r * r || t <= 0.0 || t >= 1.0 {
            return None;
        }
        let b = p0.dot(d);
        let c = p0.length_squared() - r * r;
        let disc = (b * b - a * c).max(0.0);
        p0 + d * ((-b - disc.sqrt()) / a).clamp(0.0, 1.0)
    };
    x.x = pole.foot.x + target.x;
    x.z = pole.foot.z + target.y;
    Some(Vec3::new(target.x, 0.0, target.y).normalize_or(Vec3::X))
}

/// The point of segment `pq` nearest the pole's axis within its height: `(t, horizontal
/// offset from the axis)`, or `None` when the segment misses the pole's height.
pub(super) fn nearest_to_axis(p: Vec3, q: Vec3, pole: &PoleCapsule) -> Option<(f32, glam::Vec2)> {
    let top = pole.foot.y + pole.length;
    let d = q - p;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    if d.y.abs() < 1.0e-12 {
        if p.y < pole.foot.y || p.y > top {
            return None;
        }
    } else {
        let (ta, tb) = ((pole.foot.y - p.y) / d.y, (top - p.y) / d.y);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return None;
        }
    }
    let a = glam::Vec2::new(p.x - pole.foot.x, p.z - pole.foot.z);
    let dd = glam::Vec2::new(d.x, d.z);
    let len2 = dd.length_squared();
    let t = if len2 > 0.0 {
        (-a.dot(dd) / len2).clamp(t0, t1)
    } else {
        t0
    };
    Some((t, a + dd * t))
}

/// Hold one cloth edge out of the pole's cylinder. Returns whether it moved.
fn pole_edge(
    x: &mut Points,
    x0: &Points,
    weights: &[f32],
    [a, b]: [usize; 2],
    (pole, ground): (&PoleCapsule, f32),
    solid: SolidContact,
) -> bool {
    let r = pole.radius;
    let (pa, pb) = (x.get(a), x.get(b));
    // Cheap reject: the edge's horizontal box (now and at the start) misses the pole's.
    let (qa, qb) = (x0.get(a), x0.get(b));
    let f = pole.foot;
    let lo = pa.min(pb).min(qa).min(qb);
    let hi = pa.max(pb).max(qa).max(qb);
    if lo.x > f.x + r || hi.x < f.x - r || lo.z > f.z + r || hi.z < f.z - r {
        return false;
    }
    let Some((t, off)) = nearest_to_axis(pa, pb, pole) else {
        return false;
    };
    let dist = off.length();
    // The side the edge was on at the start: where its nearest point was, and whether the
    // axis has since passed between its ends.
    let start = nearest_to_axis(qa, qb, pole).map(|(_, o)| o);
    let cross = |p: Vec3, q: Vec3| {
        let (u, v) = (
            glam::Vec2::new(q.x - p.x, q.z - p.z),
            glam::Vec2::new(f.x - p.x, f.z - p.z),
        );
        u.perp_dot(v)
    };
    let flipped = cross(pa, pb) * cross(qa, qb) < 0.0 && t > 0.0 && t < 1.0;
    let dir = match start {
        Some(o) if o.length_squared() > 1.0e-14 && (flipped || o.dot(off) < 0.0) => o.normalize(),
        _ if dist > 1.0e-7 => off / dist,
        // Right through the axis: back out on the side it started on.
        Some(o) if o.length_squared() > 1.0e-14 => o.normalize(),
        _ => return false,
    };
    let along = off.dot(dir);
    let depth = r - along;
    let crossed = flipped || off.dot(dir) < 0.0;
    if depth <= 0.0 || (!crossed && dist >= r) {
        return false;
    }
    let (wa, wb) = (weights[a], weights[b]);
    let denom = wa * (1.0 - t) * (1.0 - t) + wb * t * t;
    if denom <= 0.0 {
        return false;
    }
    let normal = Vec3::new(dir.x, 0.0, dir.y);
    let lambda = depth / denom;
    let (da, db) = (
        normal * (wa * (1.0 - t) * lambda),
        normal * (wb * t * lambda),
    );
    let (mut na, mut nb) = (pa + da, pb + db);
    // Friction on the nearest point's motion relative to the pole.
    let c_now = na.lerp(nb, t);
    let c_start = qa.lerp(qb, t);
    let rel = c_now - c_start - solid.pole_shift;
    let slide = rel - normal * rel.dot(normal);
    let cut = friction_cut(slide, depth, solid.pole_friction);
    if cut != Vec3::ZERO {
        let mu = 1.0 / denom;
        na -= cut * (wa * (1.0 - t) * mu);
        nb -= cut * (wb * t * mu);
        // Friction undoes a slide, which may be a climb out of the ground: it must not put
        // an end back under it (an edge under the pole's foot passes beneath the pole).
        na.y = na.y.max(pa.y.min(ground));
        nb.y = nb.y.max(pb.y.min(ground));
    }
    x.set(a, na);
    x.set(b, nb);
    true
}

#[cfg(test)]
mod tests {
    use super::first_edge_from;

    #[test]
    fn galloping_finds_what_a_binary_search_over_all_edges_finds() {
        // A cloth's edges, sorted by their first point, with runs of every length and gaps.
        let edges: Vec<[u32; 2]> = (0..60u32)
            .flat_map(|a| (0..(a * 7 % 5)).map(move |k| [a, a + k + 1]))
            .collect();
        for from_point in 0..62 {
            let from = edges.partition_point(|e| e[0] < from_point);
            for a in from_point as usize..64 {
                let all = edges.partition_point(|e| (e[0] as usize) < a);
                assert_eq!(
                    first_edge_from(&edges, from, a),
                    all,
                    "from {from}, point {a}"
                );
            }
        }
    }
}
