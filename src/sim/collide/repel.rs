//! Layers kept the thickness apart. Once a frame the point–triangle pairs of other layers
//! within the thickness plus a margin are gathered, each with the side of the triangle its
//! point is on; every sub-step pushes each pair's point back to the thickness on that side,
//! with Coulomb friction between the layers. Pairs that meet from further away within one
//! frame are the guard's ([`super::guard`]).

use super::patches::{cell_triangles, Patches};
use crate::sim::lanes::Points;
use glam::Vec3;

/// Margin of the gathering, in thicknesses: a pair is gathered when its point lies within
/// `(1 + MARGIN)` thicknesses of the triangle's plane.
pub const MARGIN: f32 = 1.0;

/// How far outside a triangle, in barycentric terms, its point still counts as over it, so
/// a point over the shared edge of two triangles is held by both.
const BARY_SLACK: f32 = 0.1;

/// How layers touch: their least distance and friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfContact {
    /// Least distance between layers, m.
    pub thickness: f32,
    /// Coulomb friction between layers.
    pub friction: f32,
}

/// One gathered pair: a point, a triangle of another layer, and the side it is on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pair {
    point: u32,
    tri: [u32; 3],
    side: f32,
}

/// The gathered pairs; dropping them costs only a gathering.
#[derive(Debug, Clone, Default)]
pub struct RepelScratch {
    pairs: Vec<Pair>,
}

impl RepelScratch {
    /// Pairs gathered this frame.
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.pairs.len()
    }
}

/// Gather the pairs of an `nx` x `ny` grid at `x` (the frame's start), using `patches`
/// already fitted to `x`.
pub(super) fn gather(
    (nx, _): (usize, usize),
    x: &Points,
    patches: &mut Patches,
    contact: SelfContact,
    s: &mut RepelScratch,
) {
    s.pairs.clear();
    let reach = (1.0 + MARGIN) * contact.thickness;
    patches.find_pairs(reach);
    let mut near = Vec::new();
    for &[a, b] in &patches.pairs {
        let (pa, pb) = (patches.list[a as usize], patches.list[b as usize]);
        for (from, to) in [(pa, pb), (pb, pa)] {
            // The cells of `to` near `from`, then each point of `from` against them.
            patches.cells_meeting(&to, (from.lo, from.hi), reach, &mut near);
            if !near.is_empty() {
                let (lo, hi) = (to.lo - reach, to.hi + reach);
                for j in from.c0.1..=from.c1.1 {
                    for i in from.c0.0..=from.c1.0 {
                        let p = x.get(j * nx + i);
                        if p.cmpge(lo).all() && p.cmple(hi).all() {
                            gather_point(nx, x, (i, j), patches, &near, reach, &mut s.pairs);
                        }
                    }
                }
            }
            if a == b {
                break;
            }
        }
    }
    if std::env::var("DBG").is_ok() {
        let selfs = patches.pairs.iter().filter(|p| p[0] == p[1]).count();
        eprintln!("gather: {} patch pairs ({} self), {} raw pairs", patches.pairs.len(), selfs, s.pairs.len());
    }
    s.pairs.sort_unstable_by_key(|p| (p.point, p.tri));
    s.pairs.dedup_by_key(|p| (p.point, p.tri));
}

/// Point `(i, j)` against the triangles of the cells `near` sharing no grid neighbour
/// with it.
fn gather_point(
    nx: usize,
    x: &Points,
    (i, j): (usize, usize),
    patches: &Patches,
    near: &[(usize, usize, usize)],
    reach: f32,
    out: &mut Vec<Pair>,
) {
    let k = j * nx + i;
    let p = x.get(k);
    for &(ci, cj, c) in near {
        // A cell with a corner within one point of (i, j) holds its own ring.
        if ci + 1 >= i && ci <= i && cj + 1 >= j && cj <= j {
            continue;
        }
        if (patches.cell_lo[c] - reach).cmpgt(p).any() || (patches.cell_hi[c] + reach).cmplt(p).any() {
            continue;
        }
        for tri in cell_triangles(nx, cj * nx + ci) {
            let corners = x.get_n(tri);
            if let Some((_, d)) = over_triangle(p, corners) {
                if d.abs() < reach {
                    out.push(Pair {
                        point: k as u32,
                        tri: tri.map(|t| t as u32),
                        side: if d >= 0.0 { 1.0 } else { -1.0 },
                    });
                }
            }
        }
    }
}

/// Barycentric coordinates of `p`'s projection on `tri` and its signed distance from the
/// plane, when the projection falls on the triangle (with [`BARY_SLACK`]).
fn over_triangle(p: Vec3, [a, b, c]: [Vec3; 3]) -> Option<([f32; 3], f32)> {
    let (e1, e2) = (b - a, c - a);
    let n = e1.cross(e2);
    let area2 = n.length_squared();
    if area2 <= 1.0e-20 {
        return None;
    }
    let w = p - a;
    let v = w.cross(e2).dot(n) / area2;
    let u = e1.cross(w).dot(n) / area2;
    let bary = [1.0 - v - u, v, u];
    if bary.iter().any(|&t| t < -BARY_SLACK) {
        return None;
    }
    Some((bary, w.dot(n) / area2.sqrt()))
}

/// Push every gathered pair at `x` apart to the thickness on its side, with friction on the
/// motion since `x0` (the sub-step's start). Points with `weights[i] == 0` do not move.
/// Where a pair was already too close at the sub-step's start, that part of the push moves
/// `x0` too, so resolving old overlap adds no speed. Returns how many pairs were pushed.
pub fn repel(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    contact: SelfContact,
    s: &RepelScratch,
) -> u32 {
    let mut pushed = 0;
    let h = contact.thickness;
    for pair in &s.pairs {
        let k = pair.point as usize;
        let tri = pair.tri.map(|t| t as usize);
        let p = x.get(k);
        let corners = x.get_n(tri);
        let Some((bary, d)) = over_triangle(p, corners) else {
            continue;
        };
        let depth = h - d * pair.side;
        if depth <= 0.0 {
            continue;
        }
        let bary = clamp_bary(bary);
        let wp = weights[k];
        let wt = tri.map(|t| weights[t]);
        let denom = wp + (0..3).map(|m| wt[m] * bary[m] * bary[m]).sum::<f32>();
        if denom <= 0.0 {
            continue;
        }
        let [a, b, c] = corners;
        let normal = (b - a).cross(c - a).normalize() * pair.side;
        // The part of the overlap the sub-step started with.
        let old = {
            let start = x0.get_n(tri);
            over_triangle(x0.get(k), start).map_or(0.0, |(_, d0)| (h - d0 * pair.side).clamp(0.0, depth))
        };
        // Friction: the point's slide over the triangle this sub-step, cut by μ·depth.
        let at = |q: [Vec3; 3]| q[0] * bary[0] + q[1] * bary[1] + q[2] * bary[2];
        let rel = (p - x0.get(k)) - (at(corners) - at(x0.get_n(tri)));
        let slide = rel - normal * rel.dot(normal);
        let len = slide.length();
        let cut = if len > 0.0 {
            slide * (contact.friction * depth / len).min(1.0)
        } else {
            Vec3::ZERO
        };
        let lambda = 1.0 / denom;
        let along = normal * depth - cut;
        let back = normal * old;
        x.set(k, p + along * (wp * lambda));
        x0.set(k, x0.get(k) + back * (wp * lambda));
        for m in 0..3 {
            let f = wt[m] * bary[m] * lambda;
            if f != 0.0 {
                x.set(tri[m], x.get(tri[m]) - along * f);
                x0.set(tri[m], x0.get(tri[m]) - back * f);
            }
        }
        pushed += 1;
    }
    pushed
}

fn clamp_bary(b: [f32; 3]) -> [f32; 3] {
    let c = b.map(|t| t.max(0.0));
    let sum = c[0] + c[1] + c[2];
    if sum > 0.0 {
        c.map(|t| t / sum)
    } else {
        [1.0 / 3.0; 3]
    }
}
