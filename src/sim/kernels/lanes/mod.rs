//! The data-parallel layout the fast kernels share: points as structure-of-arrays, the grid's
//! spring families as constant index offsets, runtime SIMD dispatch and fixed row bands for
//! threads.
//!
//! Every kernel computes each element from inputs no other element of the same loop writes,
//! so the result is the same bit for bit whatever the SIMD width, the band split or the number
//! of threads.

use crate::sim::mesh::cloth::SpringKind;
use glam::Vec3;
use std::ops::Range;
use std::sync::Arc;

mod families;
mod points;
mod simd;
mod threads;
pub use families::*;
pub use points::*;
pub use simd::*;
pub use threads::*;
