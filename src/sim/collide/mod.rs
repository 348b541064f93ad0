//! Contact: the cloth against the ground, the pole and itself, in one place.
//!
//! `layers`: self-collision, layers kept the thickness apart by a patch broad phase and a
//! point–triangle narrow phase. `pole`: the ground and the pole, the paper's point contact
//! and the solid pole that holds edges out too. `untangle`: self-collision's fail-safe,
//! impact zones that leave no new crossing. Each runs once a sub-step, in the order the
//! frame's stage list gives (`frame/step.rs`); the stages that call them are in
//! `frame/stages.rs`.

mod layers;
mod pole;
mod untangle;

pub use layers::{resolve_self_collisions, CollisionScratch, SelfContact};
pub(crate) use pole::push_out_of_pole;
pub use pole::{
    resolve_contacts, resolve_contacts_gripping, resolve_solid_contacts, PoleCapsule, SolidContact,
};
pub use untangle::{untangle, PoleGuard, UntangleCounts, UntangleScratch, ZoneLimits, ZoneSprings};
