//! Contacts: cloth points never end below the ground plane or inside the pole's capsule.

use super::lanes::{simd_kernel, Points, Xyz, XyzMut};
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
    let mut moved = 0;
    let top = pole.foot.y + pole.length;
    let n = positions.len();
    let mut flags = [0u32; CONTACT_CHUNK];
    for start in (0..n).step_by(CONTACT_CHUNK) {
        let end = (start + CONTACT_CHUNK).min(n);
        let near = Reach {
            ground,
            foot: pole.foot,
            top,
            radius: pole.radius,
        };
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
            let i = start + k;
            let mut touched = false;
            if positions.y[i] < ground {
                positions.y[i] = ground;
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
            moved += touched as usize;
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

simd_kernel! {
    /// `v = (x − x0) / h` for the free points, so velocities match the corrected positions.
    pub fn velocity_from_positions(v: XyzMut<'_>, x: Xyz<'_>, x0: Xyz<'_>, w: &[f32], inv_h: f32) {
        let n = v.x.len();
        let w = &w[..n];
        macro_rules! axis {
            ($v:expr, $x:expr, $x0:expr) => {{
                let (v, x, x0) = (&mut $v[..n], &$x[..n], &$x0[..n]);
                for i in 0..n {
                    v[i] = if w[i] > 0.0 { (x[i] - x0[i]) * inv_h } else { v[i] };
                }
            }};
        }
        axis!(v.x, x.x, x0.x);
        axis!(v.y, x.y, x0.y);
        axis!(v.z, x.z, x0.z);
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
