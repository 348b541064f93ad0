//! Force distribution (paper §3.1, eq. 5–6), in method.md's momentum-conserving reading:
//! the part of a strong force on few points beyond `m·μ` is shared by the whole cloth.

use crate::sim::kernels::lanes::Points;
use glam::Vec3;

/// An external force on one point of the set of driven points (the pole's S, a grabbed point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivenForce {
    /// The point the force acts on.
    pub point: u32,
    /// The force in newtons.
    pub force: Vec3,
}

/// What distribution did this step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Distribution {
    /// The acceleration every point received from the shared excess, m/s².
    pub acceleration: Vec3,
    /// The summed excess force that was moved off the driven points, N.
    pub excess: Vec3,
}

/// Add the driven forces into `forces`, sharing each one's excess over `point_mass · mu`.
///
/// With `enabled` false every driven point keeps its whole force (the Provot baseline). Either
/// way the sum of all forces added equals the sum of the driven forces: only where they act
/// changes. All points have mass `point_mass`.
pub fn distribute_force(
    forces: &mut Points,
    point_mass: f32,
    driven: &[DrivenForce],
    mu: f32,
    enabled: bool,
) -> Distribution {
    let threshold = point_mass * mu;
    let mut excess = Vec3::ZERO;
    for d in driven {
        let magnitude = d.force.length();
        let local = if enabled && magnitude > threshold {
            let local = d.force * (threshold / magnitude);
            excess += d.force - local;
            local
        } else {
            d.force
        };
        let i = d.point as usize;
        forces.set(i, forces.get(i) + local);
    }
    if excess == Vec3::ZERO {
        return Distribution::default();
    }
    let acceleration = excess / (point_mass * forces.len() as f32);
    let share = acceleration * point_mass;
    for (axis, add) in [
        (&mut forces.x, share.x),
        (&mut forces.y, share.y),
        (&mut forces.z, share.z),
    ] {
        axis.iter_mut().for_each(|f| *f += add);
    }
    Distribution {
        acceleration,
        excess,
    }
}
