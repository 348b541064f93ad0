//! The data-parallel layout the fast kernels share: points as structure-of-arrays, runtime
//! SIMD dispatch and fixed row bands for threads (and, re-exported from `mesh`, the grid's
//! spring families as constant index offsets).
//!
//! Every kernel computes each element from inputs no other element of the same loop writes,
//! so the result is the same bit for bit whatever the SIMD width, the band split or the number
//! of threads.

use glam::Vec3;
use std::ops::Range;
use std::sync::Arc;

mod points;
mod simd;
mod threads;
pub use crate::sim::mesh::families::*;
pub use points::*;
pub use simd::*;
pub use threads::*;
