//! The point layout, the SIMD kernel macro and the thread bands every stage runs on.

pub(crate) mod lanes;
