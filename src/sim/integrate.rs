//! The time integrators: Kang et al.'s approximate implicit step (paper eq. 1–4) and
//! symplectic Euler as the explicit baseline.

use super::cloth::ClothGrid;
use glam::Vec3;

/// A point whose velocity at the end of this step is fixed in advance (a kinematic pole or
/// grab); its neighbours see that velocity change in the implicit sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prescribed {
    /// The point.
    pub point: u32,
    /// Its velocity after the step, m/s.
    pub velocity: Vec3,
}

/// Scratch buffers the Kang step reuses between frames, so stepping allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct KangScratch {
    dv_star: Vec<Vec3>,
    neighbour_sum: Vec<Vec3>,
    denominator: Vec<f32>,
}

/// One approximate implicit step (eq. 4) followed by `v += Δv, x += h·v` (eq. 1).
///
/// Each point's own estimate `Δv* = F h / (m + h C + h² K)` is refined once with its spring
/// neighbours' estimates: `Δv = (F h + Σ_j (h c + h² k_ij) Δv*_j) / (m + h C + h² K)`, where
/// `K = Σ_j k_ij` and `C` sums the damping `c` of the point's springs (damping enters the
/// sweep as Baraff–Witkin's velocity Jacobian, so it is stable at any size).
#[allow(clippy::too_many_arguments)]
pub fn kang_step(
    grid: &ClothGrid,
    stiffness: [f32; 3],
    damping: f32,
    point_mass: f32,
    h: f32,
    forces: &[Vec3],
    prescribed: &[Prescribed],
    positions: &mut [Vec3],
    velocities: &mut [Vec3],
    scratch: &mut KangScratch,
) {
    let n = positions.len();
    let s = &grid.springs;
    scratch.dv_star.resize(n, Vec3::ZERO);
    scratch.neighbour_sum.clear();
    scratch.neighbour_sum.resize(n, Vec3::ZERO);
    scratch.denominator.resize(n, 0.0);
    let h2 = h * h;
    for (i, c) in grid.spring_counts.iter().enumerate() {
        let springs = (c[0] as f32) + (c[1] as f32) + (c[2] as f32);
        let k_sum =
            c[0] as f32 * stiffness[0] + c[1] as f32 * stiffness[1] + c[2] as f32 * stiffness[2];
        let denom = point_mass + h * damping * springs + h2 * k_sum;
        scratch.denominator[i] = denom;
        scratch.dv_star[i] = forces[i] * (h / denom);
    }
    for p in prescribed {
        let i = p.point as usize;
        scratch.dv_star[i] = p.velocity - velocities[i];
    }
    let ranges = [
        (0, s.structural_end, stiffness[0]),
        (s.structural_end, s.shear_end, stiffness[1]),
        (s.shear_end, s.len(), stiffness[2]),
    ];
    let dv_star = &scratch.dv_star;
    let sum = &mut scratch.neighbour_sum;
    for (start, end, k) in ranges {
        let w = h * damping + h2 * k;
        for i in start..end {
            let (a, b) = (s.a[i] as usize, s.b[i] as usize);
            sum[a] += dv_star[b] * w;
            sum[b] += dv_star[a] * w;
        }
    }
    for i in 0..n {
        let dv = (forces[i] * h + sum[i]) / scratch.denominator[i];
        velocities[i] += dv;
    }
    set_prescribed(prescribed, velocities);
    for (x, v) in positions.iter_mut().zip(velocities.iter()) {
        *x += *v * h;
    }
}

/// One symplectic Euler step: `v += F h / m`, then `x += h·v`.
pub fn explicit_step(
    point_mass: f32,
    h: f32,
    forces: &[Vec3],
    prescribed: &[Prescribed],
    positions: &mut [Vec3],
    velocities: &mut [Vec3],
) {
    let scale = h / point_mass;
    for (v, f) in velocities.iter_mut().zip(forces) {
        *v += *f * scale;
    }
    set_prescribed(prescribed, velocities);
    for (x, v) in positions.iter_mut().zip(velocities.iter()) {
        *x += *v * h;
    }
}

fn set_prescribed(prescribed: &[Prescribed], velocities: &mut [Vec3]) {
    for p in prescribed {
        velocities[p.point as usize] = p.velocity;
    }
}
