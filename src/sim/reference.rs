//! The plain, one-spring-at-a-time implementation of each stage, over `Vec3` arrays and the
//! grid's spring lists, in storage order. The fast kernels in the stage files are tested
//! against it, and the benches time both in one run.

use super::collide::{push_out_of_pole, PoleCapsule};
use crate::sim::dynamics::constraints::{ConstraintReport, STRAIN_TOLERANCE};
use crate::sim::dynamics::forces::SKIN_FRICTION;
use crate::sim::dynamics::integrate::Prescribed;
use crate::sim::frame::context::StepContext;
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;

/// Spring forces (Hooke's law plus damping along the spring) added into `forces`.
pub fn add_spring_forces(
    grid: &ClothGrid,
    stiffness: [f32; 3],
    damping: f32,
    positions: &[Vec3],
    velocities: &[Vec3],
    forces: &mut [Vec3],
) {
    let s = &grid.springs;
    let ranges = [
        (0, s.structural_end, stiffness[0]),
        (s.structural_end, s.shear_end, stiffness[1]),
        (s.shear_end, s.len(), stiffness[2]),
    ];
    for (start, end, k) in ranges {
        for i in start..end {
            let (a, b) = (s.a[i] as usize, s.b[i] as usize);
            let d = positions[b] - positions[a];
            let len = d.length();
            if len <= f32::EPSILON {
                continue;
            }
            let dir = d * (1.0 / len);
            let rel_speed = (velocities[b] - velocities[a]).dot(dir);
            let f = dir * (k * (len - s.rest[i]) + damping * rel_speed);
            forces[a] += f;
            forces[b] -= f;
        }
    }
}

/// Gravity, air drag and wind on the free points (`held[i]` false), added into `forces`.
///
/// The aerodynamic force of a triangle is `aero · area · |v_rel| ((v_rel · n) n + c_t v_t)`:
/// quadratic drag (`aero` = ½ρC) on the normal part plus a little skin friction on the
/// tangential part (`c_t` = [`SKIN_FRICTION`], so wind along the flag streams it out), shared
/// by its three corners. The per-point coefficient is capped at `m/h`, so one step cannot
/// reverse the relative air speed, which would go unstable for very light cloth.
pub fn add_external_forces(
    ctx: &StepContext,
    wind: Vec3,
    positions: &[Vec3],
    velocities: &[Vec3],
    forces: &mut [Vec3],
) {
    let (grid, params, h, point_mass) = (ctx.grid, ctx.params, ctx.h, ctx.point_mass);
    let held: Vec<bool> = (0..positions.len()).map(|i| ctx.held(i)).collect();
    let gravity = Vec3::new(0.0, -params.gravity * point_mass, 0.0);
    let drag = params.air_drag * point_mass;
    for i in 0..forces.len() {
        if !held[i] {
            forces[i] += gravity - drag * velocities[i];
        }
    }
    if params.aero == 0.0 {
        return;
    }
    let cap = point_mass / h;
    for t in &grid.triangles {
        let [a, b, c] = t.map(|v| v as usize);
        let n_raw = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        let twice_area = n_raw.length();
        if twice_area <= f32::EPSILON {
            continue;
        }
        let n = n_raw * (1.0 / twice_area);
        let v_rel = wind - (velocities[a] + velocities[b] + velocities[c]) * (1.0 / 3.0);
        let coeff = (params.aero * twice_area / 6.0 * v_rel.length()).min(cap);
        let normal = n * v_rel.dot(n);
        let f = (normal + (v_rel - normal) * SKIN_FRICTION) * coeff;
        for v in [a, b, c] {
            if !held[v] {
                forces[v] += f;
            }
        }
    }
}

/// Scratch buffers the reference Kang step reuses between calls.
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
pub fn kang_step(
    ctx: &StepContext,
    forces: &[Vec3],
    prescribed: &[Prescribed],
    positions: &mut [Vec3],
    velocities: &mut [Vec3],
    scratch: &mut KangScratch,
) {
    let (grid, point_mass, h) = (ctx.grid, ctx.point_mass, ctx.h);
    let (stiffness, damping) = (ctx.stiffness(), ctx.damping());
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
        sweeps: iterations + 1,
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

/// Push free points out of the ground (`y ≥ ground`) and out of the pole capsule.
///
/// A point inside the pole leaves it on the side it was on at the start of the step
/// (`previous`), so cloth never tunnels through the pole to its far side. Returns how many
/// points were moved. Velocities are made consistent afterwards by the frame.
pub fn resolve_contacts(
    positions: &mut [Vec3],
    previous: &[Vec3],
    held: &[bool],
    ground: f32,
    pole: &PoleCapsule,
) -> usize {
    let mut moved = 0;
    let top = pole.foot.y + pole.length;
    for ((x, &h), x0) in positions.iter_mut().zip(held).zip(previous) {
        if h {
            continue;
        }
        let mut touched = false;
        if x.y < ground {
            x.y = ground;
            touched = true;
        }
        if x.y <= top && x.y >= pole.foot.y {
            touched |= push_out_of_pole(x, *x0, pole);
        }
        moved += touched as usize;
    }
    moved
}
