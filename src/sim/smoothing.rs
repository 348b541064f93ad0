//! Angle smoothing against zigzags (paper §3.2, eq. 7):
//! `P'_i = α P_i + (1 − α) (P_{i−1} + P_{i+1}) / 2` along rows and columns.

use super::cloth::ClothGrid;
use glam::Vec3;

/// Pull each free point toward the midpoint of its row and column neighbours.
///
/// α is the weight a point keeps of itself (1 leaves the cloth untouched). A point with two
/// neighbours in both directions uses the mean of the two midpoints; on an edge, the one
/// direction it has; corners and held points stay. New positions are computed from a copy
/// (`scratch`), so the result does not depend on the order points are visited.
pub fn smooth_angles(
    grid: &ClothGrid,
    positions: &mut [Vec3],
    held: &[bool],
    alpha: f32,
    scratch: &mut Vec<Vec3>,
) {
    if alpha >= 1.0 {
        return;
    }
    let (nx, ny) = (grid.nx, grid.ny);
    scratch.clear();
    scratch.extend_from_slice(positions);
    let old = &scratch[..];
    for j in 0..ny {
        let interior_row = j > 0 && j + 1 < ny;
        for i in 0..nx {
            let p = j * nx + i;
            if held[p] {
                continue;
            }
            let interior_col = i > 0 && i + 1 < nx;
            let mid = match (interior_col, interior_row) {
                (true, true) => (old[p - 1] + old[p + 1] + old[p - nx] + old[p + nx]) * 0.25,
                (true, false) => (old[p - 1] + old[p + 1]) * 0.5,
                (false, true) => (old[p - nx] + old[p + nx]) * 0.5,
                (false, false) => continue,
            };
            positions[p] = old[p] * alpha + mid * (1.0 - alpha);
        }
    }
}
