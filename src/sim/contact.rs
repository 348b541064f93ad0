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
    for (i, &w) in weights.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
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
    moved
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
