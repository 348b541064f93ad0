//! Provot's deformation constraints (inverse dynamics, Provot 1995): shorten every
//! super-elastic structural or shear spring back to `(1 + τc)·l0`, repeated until none is over.

use super::cloth::ClothGrid;
use glam::Vec3;

/// Relative slack over `(1 + τc)·l0` that still counts as satisfied, so rounding alone never
/// keeps the pass iterating.
pub const STRAIN_TOLERANCE: f32 = 1.0e-3;

/// What the constraint pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ConstraintReport {
    /// Passes over the springs that found and corrected at least one super-elastic spring.
    pub iterations: u32,
    /// True when no spring exceeds the limit (within tolerance) at the end.
    pub converged: bool,
}

/// Run the constraint pass over structural and shear springs, at most `max_iterations` times.
///
/// Held points (`held[i]`) never move: a spring with one held end moves only its free end,
/// and one with two held ends is left alone. Springs are visited in their fixed storage order
/// (structural rows, then columns, then shear), so the result is deterministic.
pub fn strain_limit(
    grid: &ClothGrid,
    positions: &mut [Vec3],
    held: &[bool],
    tau_c: f32,
    max_iterations: u32,
) -> ConstraintReport {
    let s = &grid.springs;
    let m = s.constrained_len();
    let stretch = 1.0 + tau_c;
    let trigger = stretch * (1.0 + STRAIN_TOLERANCE);
    let (a_idx, b_idx, rest) = (&s.a[..m], &s.b[..m], &s.rest[..m]);
    let mut pass = |correct: bool| -> bool {
        let mut found = false;
        for i in 0..m {
            let (a, b) = (a_idx[i] as usize, b_idx[i] as usize);
            let d = positions[b] - positions[a];
            let len2 = d.length_squared();
            let trigger_len = trigger * rest[i];
            if len2 <= trigger_len * trigger_len {
                continue;
            }
            let (held_a, held_b) = (held[a], held[b]);
            if held_a && held_b {
                continue;
            }
            found = true;
            if !correct {
                return true;
            }
            let len = len2.sqrt();
            let correction = d * ((len - stretch * rest[i]) / len);
            match (held_a, held_b) {
                (false, false) => {
                    let half = correction * 0.5;
                    positions[a] += half;
                    positions[b] -= half;
                }
                (true, false) => positions[b] -= correction,
                _ => positions[a] += correction,
            }
        }
        found
    };
    let mut iterations = 0;
    let converged = loop {
        if iterations == max_iterations {
            break !pass(false);
        }
        if !pass(true) {
            break true;
        }
        iterations += 1;
    };
    ConstraintReport {
        iterations,
        converged,
    }
}

/// Long-range attachments (tethers; Kim, Chentanez and Müller 2012): no point may be farther
/// from its anchor in S than `(1 + τc)` times their rest distance. Moves the free point only,
/// as Provot's rule does for a spring with one held end. An addition to the paper, switched
/// by `Params::tethers`; it lets the capped pass hold a hanging cloth's weight.
pub fn tether(grid: &ClothGrid, positions: &mut [Vec3], held: &[bool], tau_c: f32) -> usize {
    let stretch = 1.0 + tau_c;
    let mut moved = 0;
    for &(p, s, rest) in &grid.tethers {
        let (p, s) = (p as usize, s as usize);
        if held[p] {
            continue;
        }
        let d = positions[p] - positions[s];
        let limit = stretch * rest;
        let len2 = d.length_squared();
        if len2 > limit * limit {
            positions[p] = positions[s] + d * (limit / len2.sqrt());
            moved += 1;
        }
    }
    moved
}
