//! Contact: the cloth against the ground, the pole and itself, gathered once a frame and
//! guaranteed.
//!
//! At the frame's start the pairs of a point and a triangle of another layer within reach
//! are gathered (`repel`). Every sub-step pushes those pairs apart to the thickness and
//! keeps points out of the ground and the pole (`pole`), one vector pass. At the frame's end
//! the solid pole holds every edge out of it, and the guard (`guard`) takes back motion
//! until no edge passes through a triangle or the pole. The broad phase (`patches`) serves
//! both. `docs/contact.md` gives the reasoning and the numbers.

mod guard;
mod patches;
mod pole;
mod repel;

pub use guard::{GuardCounts, GuardLimits, HALVINGS, ROUNDS};
pub use patches::{CONE_LIMIT, PATCH};
pub(crate) use pole::push_out_of_pole;
pub use pole::{
    hold_off_pole, hold_radius, resolve_contacts, resolve_contacts_gripping, PoleCapsule,
    SolidContact,
};
pub use repel::{SelfContact, MARGIN};

use crate::sim::lanes::Points;

/// The contact step's scratch: the broad phase, the gathered pairs and what the guard held
/// back. Dropping it costs only a rebuild.
#[derive(Debug, Clone, Default)]
pub struct ContactScratch {
    repel: repel::RepelScratch,
    guard: guard::GuardScratch,
}

impl ContactScratch {
    /// Pairs the last gathering found.
    pub fn gathered(&self) -> usize {
        self.repel.len()
    }

    /// The points the last guard held back.
    pub fn held_back(&self) -> impl Iterator<Item = usize> + '_ {
        self.guard.held_back()
    }
}

/// Gather, at `x` (the frame's start) of an `nx` x `ny` grid, the pairs of a point and a
/// triangle of another layer within `(1 + MARGIN)` thicknesses, each with its side.
pub fn gather(dims: (usize, usize), x: &Points, contact: SelfContact, s: &mut ContactScratch) {
    if dims.0 < 2 || dims.1 < 2 {
        s.repel = repel::RepelScratch::default();
        return;
    }
    s.guard.patches.refit(dims, x);
    repel::gather(dims, x, &mut s.guard.patches, contact, &mut s.repel);
}

/// Push the gathered pairs at `x` apart to the thickness on their sides, with friction on
/// the motion since `x0` (the sub-step's start, moved where old overlap is resolved, so
/// that adds no speed); held points (`weights[i] == 0`) stay. Returns the pairs pushed.
pub fn repel(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    contact: SelfContact,
    s: &ContactScratch,
) -> u32 {
    repel::repel(x, x0, weights, contact, &s.repel)
}

/// The guarantee at the frame's end: take back motion (relative to the pole) from the
/// points of every crossing at `x` until none is left. `start` is the frame's start, which
/// had none; held points (`weights[i] == 0`) keep their motion. `edges` are the grid's.
pub fn guard(
    dims: (usize, usize),
    edges: &[[u32; 2]],
    x: &mut Points,
    start: &Points,
    weights: &[f32],
    limits: GuardLimits<'_>,
    s: &mut ContactScratch,
) -> GuardCounts {
    guard::guard(dims, edges, x, start, weights, limits, &mut s.guard)
}
