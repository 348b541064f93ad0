//! Contact: the cloth against the ground, the pole and itself, in one place.
//!
//! `bounds`: contact that cannot cross, per-point motion bounds with a response within them
//! (the `contact` switch). `pole`: the ground and the paper's point contact with the pole,
//! which the paper's presets use. The stages that call them are in `frame/stages.rs`.

mod bounds;
mod pole;

pub use bounds::{
    repel_layers, repel_pole, Reach, Response, Window, BOUND_SHARE, POLE_BOUND_SHARE,
};
pub(crate) use pole::push_out_of_pole;
pub use pole::{resolve_contacts, resolve_contacts_gripping, resolve_ground, PoleCapsule};
