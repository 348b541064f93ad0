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

/// Cut the sliding `slide` (motion relative to the surface, normal part removed) by Coulomb
/// friction `mu` for a push of `depth`: returns what to take off.
pub(crate) fn friction_cut(slide: Vec3, depth: f32, mu: f32) -> Vec3 {
    let len = slide.length();
    if len <= 0.0 || mu <= 0.0 {
        return Vec3::ZERO;
    }
    slide * (mu * depth / len).min(1.0)
}

/// Keep free points (`weights[i] > 0`) above the ground (`y ≥ ground`), with Coulomb
/// friction `friction` on their slide since `previous` (the contact stage when the bounds
/// hold the pole). Returns how many points were moved.
pub fn resolve_ground(
    positions: &mut Points,
    previous: &Points,
    weights: &[f32],
    ground: f32,
    friction: f32,
) -> usize {
    let mut moved = 0;
    for i in 0..positions.len() {
        if positions.y[i] >= ground || weights[i] <= 0.0 {
            continue;
        }
        let depth = ground - positions.y[i];
        positions.y[i] = ground;
        let (x, x0) = (positions.get(i), previous.get(i));
        let slide = Vec3::new(x.x - x0.x, 0.0, x.z - x0.z);
        positions.set(i, x - friction_cut(slide, depth, friction));
        moved += 1;
    }
    moved
}
