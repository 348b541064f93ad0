//! The response: layers and the pole push the cloth out to an offset, each primitive only in
//! its own offset region, with Coulomb friction, and adding no speed for a gap the sub-step
//! started with.

use super::geometry::{point_triangle, Feature};
use super::window::{nearest_on_axis, Window};
use crate::sim::collide::pole::friction_cut;
use crate::sim::collide::PoleCapsule;
use crate::sim::kernels::lanes::Points;
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;

/// The offsets and frictions of the response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// The distance layers are pushed apart to, m (the cloth's thickness).
    pub offset: f32,
    /// Coulomb friction of the cloth on itself.
    pub friction: f32,
    /// The distance from the pole's surface the cloth is pushed out to, m.
    pub pole_offset: f32,
    /// Coulomb friction of the cloth on the pole.
    pub pole_friction: f32,
    /// How far the pole moved this sub-step, m (the pole's friction acts on motion relative
    /// to it, and its push on a gap at the sub-step's start measured where it was then).
    pub pole_shift: Vec3,
}

/// Cells apart (along rows and columns) within which a point and a triangle push nothing:
/// so close on the grid they meet only where the cloth is compressed or creased, which the
/// springs resist, and a push there would fight the cloth's own folds. They still bound the
/// motion, so they cannot cross.
const NEAR_CELLS: usize = 2;

/// Whether point `v` and every corner of `tri` lie within [`NEAR_CELLS`] of each other on
/// a grid `nx` wide.
fn near_on_grid(v: u32, tri: [u32; 3], nx: usize) -> bool {
    let (vi, vj) = (v as usize % nx, v as usize / nx);
    tri.iter().all(|&k| {
        let (i, j) = (k as usize % nx, k as usize / nx);
        vi.abs_diff(i) <= NEAR_CELLS && vj.abs_diff(j) <= NEAR_CELLS
    })
}

/// A key naming the feature of triangle `t` a point is nearest, the same for every triangle
/// that shares the feature.
fn feature_key(feature: Feature, tri: [u32; 3], t: u32) -> u64 {
    match feature {
        Feature::Face => (2u64 << 62) | u64::from(t),
        Feature::Edge(i) => {
            let (a, b) = (tri[i as usize], tri[(i as usize + 1) % 3]);
            (1u64 << 62) | (u64::from(a.min(b)) << 31) | u64::from(a.max(b))
        }
        Feature::Corner(i) => u64::from(tri[i as usize]),
    }
}

/// A push along `n` by `depth`, less friction's cut, shared by weights `w` over points `k`
/// (each weight the point's mobility times its share of the contact point); the part of the
/// push that only restores the gap the sub-step started with (`start_depth`) moves the
/// sub-step's start too, so it adds no speed.
#[allow(clippy::too_many_arguments)]
fn push<const N: usize>(
    x: &mut Points,
    x0: &mut Points,
    k: [usize; N],
    w: [f32; N],
    denom: f32,
    n: Vec3,
    (depth, start_depth): (f32, f32),
    cut: Vec3,
) {
    let (step, start) = ((n * depth - cut) / denom, n * (start_depth / denom));
    for (&i, &wi) in k.iter().zip(&w) {
        if wi != 0.0 {
            x.set(i, x.get(i) + step * wi);
            x0.set(i, x0.get(i) + start * wi);
        }
    }
}

/// Push points and triangles of the window's pairs apart to `response.offset`, with
/// friction. Returns how many pairs pushed.
pub fn repel_layers(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    grid: &ClothGrid,
    window: &Window,
    response: Response,
) -> u32 {
    let r = response.offset;
    let mut seen: Vec<u64> = Vec::new();
    let mut current = u32::MAX;
    let mut pushed = 0;
    for &[v, t] in &window.point_triangle {
        if v != current {
            current = v;
            seen.clear();
        }
        let tri = grid.triangles[t as usize];
        if near_on_grid(v, tri, grid.nx) {
            continue;
        }
        let (vi, k) = (v as usize, tri.map(|i| i as usize));
        let p = x.get(vi);
        let [a, b, c] = x.get_n(k);
        let (bary, feature) = point_triangle(p, a, b, c);
        let q = a * bary[0] + b * bary[1] + c * bary[2];
        let diff = p - q;
        let d2 = diff.length_squared();
        if d2 >= r * r || d2 < 1.0e-18 {
            continue;
        }
        if feature != Feature::Face {
            let key = feature_key(feature, tri, t);
            if seen.contains(&key) {
                continue;
            }
            seen.push(key);
        }
        let wv = weights[vi];
        let wt = [0, 1, 2].map(|i| weights[k[i]] * bary[i]);
        let denom = wv + wt[0] * bary[0] + wt[1] * bary[1] + wt[2] * bary[2];
        if denom <= 0.0 {
            continue;
        }
        let d = d2.sqrt();
        let n = diff / d;
        let depth = r - d;
        let p0 = x0.get(vi);
        let [a0, b0, c0] = x0.get_n(k);
        let q0 = a0 * bary[0] + b0 * bary[1] + c0 * bary[2];
        let start_depth = (r - (p0 - q0).dot(n)).clamp(0.0, depth);
        let rel = (p - p0) - (q - q0);
        let cut = friction_cut(rel - n * rel.dot(n), depth, response.friction);
        let (idx, w) = ([vi, k[0], k[1], k[2]], [wv, -wt[0], -wt[1], -wt[2]]);
        push(x, x0, idx, w, denom, n, (depth, start_depth), cut);
        pushed += 1;
    }
    pushed
}

/// Push the window's edges near the pole out to `response.pole_offset` from its surface, with
/// the pole's friction. Returns how many edges pushed.
pub fn repel_pole(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    grid: &ClothGrid,
    window: &Window,
    pole: &PoleCapsule,
    response: Response,
) -> u32 {
    let reach = pole.radius + response.pole_offset;
    let mut pushed = 0;
    for &e in &window.pole_edges {
        let [a, b] = grid.edges[e as usize].map(|i| i as usize);
        let (pa, pb) = (x.get(a), x.get(b));
        let (s, on_axis) = nearest_on_axis(pa, pb, pole);
        let diff = pa.lerp(pb, s) - on_axis;
        let d2 = diff.length_squared();
        if d2 >= reach * reach || d2 < 1.0e-18 {
            continue;
        }
        let w = [weights[a] * (1.0 - s), weights[b] * s];
        let denom = w[0] * (1.0 - s) + w[1] * s;
        if denom <= 0.0 {
            continue;
        }
        let d = d2.sqrt();
        let n = diff / d;
        let depth = reach - d;
        let start = x0.get(a).lerp(x0.get(b), s);
        let start_gap = (start - (on_axis - response.pole_shift)).dot(n);
        let start_depth = (reach - start_gap).clamp(0.0, depth);
        let rel = pa.lerp(pb, s) - start - response.pole_shift;
        let cut = friction_cut(rel - n * rel.dot(n), depth, response.pole_friction);
        push(x, x0, [a, b], w, denom, n, (depth, start_depth), cut);
        pushed += 1;
    }
    pushed
}
