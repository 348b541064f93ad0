//! The paper's stages and their kin: forces, force distribution, Kang's step and
//! symplectic Euler, XPBD, Provot's pass and tethers, angle smoothing, velocities.

pub(crate) mod constraints;
pub(crate) mod distribute;
pub(crate) mod forces;
pub(crate) mod integrate;
pub(crate) mod smoothing;
pub(crate) mod xpbd;
