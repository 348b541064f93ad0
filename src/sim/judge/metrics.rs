//! Quality measures that put numbers on "plausible": strain, super-elastic springs,
//! zigzag score and energy (method.md, "Quality measures").

use crate::sim::dynamics::constraints::STRAIN_TOLERANCE;
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;
use serde::Serialize;

/// The cloth's quality measures at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// Largest `l / l0 − 1` over structural springs.
    pub max_strain: f32,
    /// Fraction of structural springs stretched past τc (beyond the pass's tolerance).
    pub superelastic_fraction: f32,
    /// Mean turning angle in radians between consecutive segments along rows and columns.
    pub zigzag: f32,
    /// Kinetic energy, J.
    pub kinetic_energy: f32,
    /// Elastic energy stored in all springs, J.
    pub spring_energy: f32,
    /// Gravitational potential energy above the ground, J.
    pub gravity_energy: f32,
    /// Pairs of a triangle edge and a triangle sharing no point with it that intersect
    /// (the cloth through itself), counted exactly by brute force.
    pub self_intersections: u32,
    /// Cloth edges passing through the pole.
    pub pole_crossings: u32,
}

impl Metrics {
    /// Kinetic + spring + gravitational energy, J.
    pub fn total_energy(&self) -> f32 {
        self.kinetic_energy + self.spring_energy + self.gravity_energy
    }
}

/// Largest structural strain and the fraction of structural springs over `tau_c`.
pub fn strain_stats(grid: &ClothGrid, positions: &[Vec3], tau_c: f32) -> (f32, f32) {
    let s = &grid.springs;
    let limit = (1.0 + tau_c) * (1.0 + STRAIN_TOLERANCE) - 1.0;
    let mut max_strain = f32::NEG_INFINITY;
    let mut over = 0usize;
    for i in 0..s.structural_end {
        let len = (positions[s.b[i] as usize] - positions[s.a[i] as usize]).length();
        let strain = len / s.rest[i] - 1.0;
        max_strain = max_strain.max(strain);
        over += (strain > limit) as usize;
    }
    (max_strain, over as f32 / s.structural_end.max(1) as f32)
}

/// Mean turning angle (radians) between consecutive segments along rows and columns.
pub fn zigzag_score(grid: &ClothGrid, positions: &[Vec3]) -> f32 {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut total = 0.0f64;
    let mut count = 0usize;
    let mut turn = |a: Vec3, b: Vec3, c: Vec3| {
        let (u, v) = (b - a, c - b);
        let denom = u.length() * v.length();
        if denom > 0.0 {
            total += f64::from((u.dot(v) / denom).clamp(-1.0, 1.0).acos());
            count += 1;
        }
    };
    for j in 0..ny {
        for i in 1..nx.saturating_sub(1) {
            let p = j * nx + i;
            turn(positions[p - 1], positions[p], positions[p + 1]);
        }
    }
    for j in 1..ny.saturating_sub(1) {
        for i in 0..nx {
            let p = j * nx + i;
            turn(positions[p - nx], positions[p], positions[p + nx]);
        }
    }
    if count == 0 {
        0.0
    } else {
        (total / count as f64) as f32
    }
}

/// Kinetic, spring and gravitational energy of the cloth.
pub fn energies(
    grid: &ClothGrid,
    stiffness: [f32; 3],
    point_mass: f32,
    gravity: f32,
    ground: f32,
    positions: &[Vec3],
    velocities: &[Vec3],
) -> (f32, f32, f32) {
    let kinetic: f64 = velocities
        .iter()
        .map(|v| 0.5 * f64::from(point_mass * v.length_squared()))
        .sum();
    let potential: f64 = positions
        .iter()
        .map(|x| f64::from(point_mass * gravity * (x.y - ground)))
        .sum();
    let s = &grid.springs;
    let mut spring = 0.0f64;
    for i in 0..s.len() {
        let k = stiffness[grid.springs.kind(i) as usize];
        let stretch =
            (positions[s.b[i] as usize] - positions[s.a[i] as usize]).length() - s.rest[i];
        spring += f64::from(0.5 * k * stretch * stretch);
    }
    (kinetic as f32, spring as f32, potential as f32)
}
