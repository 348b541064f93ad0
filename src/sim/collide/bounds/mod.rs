//! Contact that cannot cross (Offset Geometric Contact, Chen et al. 2025): at a rebuild each
//! point gets a motion bound from its distance to the nearest geometry it does not belong to
//! and to the pole; motion truncated to the bounds cannot make a crossing. The response
//! pushes layers and the pole apart to an offset within those bounds.

mod geometry;
mod hash;
mod response;
mod window;

pub use response::{repel_layers, repel_pole, Response};
pub use window::{Reach, Window, BOUND_SHARE, POLE_BOUND_SHARE};
