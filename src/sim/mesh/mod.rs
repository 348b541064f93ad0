//! The cloth's grid: points, spring families, triangles, UVs and the set S, the one home of
//! the grid's topology.

pub(crate) mod cloth;
pub(crate) mod families;
