//! Forces on every mass point before distribution: spring forces with damping, gravity,
//! air drag and an aerodynamic wind force per triangle.

use super::cloth::ClothGrid;
use super::params::Params;
use glam::Vec3;

/// The wind's velocity at time `t` seconds: the mean wind plus deterministic gusts.
///
/// Gusts are a fixed sum of sines whose phases come from `wind_seed`, so a scenario replays
/// bit for bit.
pub fn wind_at(params: &Params, t: f32) -> Vec3 {
    if params.wind_speed == 0.0 {
        return Vec3::ZERO;
    }
    let mut state = params.wind_seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut phase = || {
        // splitmix64: a tiny, well-mixed generator so phases depend only on the seed.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 24) as f32 * std::f32::consts::TAU
    };
    let gust_freqs = [0.31f32, 0.73, 1.37, 2.9];
    let mut speed_var = 0.0;
    let mut dir_var = 0.0;
    for (n, f) in gust_freqs.iter().enumerate() {
        let w = 1.0 / (n + 1) as f32;
        speed_var += w * (f * std::f32::consts::TAU * t + phase()).sin();
        dir_var += w * (0.7 * f * std::f32::consts::TAU * t + phase()).sin();
    }
    // Normalise so the variation stays within ±gust of the mean speed.
    let norm: f32 = (1..=gust_freqs.len()).map(|n| 1.0 / n as f32).sum();
    let speed = params.wind_speed * (1.0 + params.wind_gust * speed_var / norm).max(0.0);
    let heading = params.wind_direction.to_radians() + params.wind_gust * 0.5 * dir_var / norm;
    Vec3::new(heading.cos(), 0.0, -heading.sin()) * speed
}

/// Tangential (skin-friction) share of the aerodynamic force, relative to the normal one.
pub const SKIN_FRICTION: f32 = 0.1;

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
            let dir = d / len;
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
#[allow(clippy::too_many_arguments)]
pub fn add_external_forces(
    grid: &ClothGrid,
    params: &Params,
    wind: Vec3,
    h: f32,
    point_mass: f32,
    held: &[bool],
    positions: &[Vec3],
    velocities: &[Vec3],
    forces: &mut [Vec3],
) {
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
        let n = n_raw / twice_area;
        let v_rel = wind - (velocities[a] + velocities[b] + velocities[c]) / 3.0;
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
