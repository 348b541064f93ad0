//! Contact: the cloth against the ground, the pole and itself, in one place.
//!
//! `layers`: self-collision, layers kept the thickness apart by a patch broad phase and a
//! point–triangle narrow phase. `pole`: the ground and the pole, the paper's point contact
//! and the solid pole that holds edges out too. `untangle`: self-collision's fail-safe,
//! impact zones that leave no new crossing. Each runs once a sub-step, in the order the
//! frame's stage list gives (`frame/step.rs`); the stages that call them are in
//! `frame/stages.rs`. `bounds`: contact that cannot cross, per-point motion bounds and their
//! response (docs/contact.md, "Motion bounds"): tested alone, not yet a stage, as its
//! rebuild costs too much for the frame.

mod bounds;
mod layers;
mod pole;
mod untangle;

pub use bounds::{
    repel_layers, repel_pole, Reach, Response, Window, BOUND_SHARE, POLE_BOUND_SHARE,
};
pub use layers::{resolve_self_collisions, CollisionScratch, SelfContact};
pub(crate) use pole::push_out_of_pole;
pub use pole::{
    resolve_contacts, resolve_contacts_gripping, resolve_solid_contacts, PoleCapsule, SolidContact,
};
pub use untangle::{untangle, PoleGuard, UntangleCounts, UntangleScratch, ZoneLimits, ZoneSprings};
