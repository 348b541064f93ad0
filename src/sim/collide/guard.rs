//! The guarantee: the frame ends with no edge through a triangle (sharing no point with it)
//! and no edge through the pole. The frame's start had none; where its end has one, the
//! points of that edge and triangle take back part of their motion over the frame (relative
//! to the pole), round after round, until none is left. A point that takes back all of it
//! is where it was at the frame's start, carried along by the pole; a cloth entirely so is
//! its start moved rigidly, which crosses nothing, so the rounds always end crossing-free.
//!
//! The crossing tests are written apart from the judge's ([`crate::sim::intersect`]): signed
//! volumes here, a plane hit and a 2D test there, so the judge can still judge this stage.

use super::patches::{cell_triangles, Patches};
use super::pole::PoleCapsule;
use crate::sim::lanes::Points;
use glam::{DVec3, Vec3};

/// Rounds that halve the motion the crossing points keep; the rounds after take all of it,
/// and past [`ROUNDS`] every free point's.
pub const HALVINGS: u32 = 3;

/// Rounds that take back the crossing points' motion before the guard takes back every
/// free point's.
pub const ROUNDS: u32 = 12;

/// Share of the pole's radius an edge may come inside it before the guard counts it as
/// crossing: half the judge's tolerance, so the guard sees every crossing the judge would.
const POLE_SLACK: f32 = 0.005;

/// What the guard did in one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GuardCounts {
    /// Crossings of the cloth through itself or the pole the frame's end had at first.
    pub crossings: u32,
    /// Points that took back part or all of their motion.
    pub held_back: u32,
    /// Rounds of testing taken (1 when nothing crossed).
    pub rounds: u32,
}

/// The guard's scratch; dropping it costs only a rebuild.
#[derive(Debug, Clone, Default)]
pub struct GuardScratch {
    pub(super) patches: Patches,
    /// The cells of each patch of a pair that meet the other's box.
    near_a: Vec<(usize, usize, usize)>,
    near_b: Vec<(usize, usize, usize)>,
    /// The positions the guard was given (the integrator's end).
    end: Points,
    /// Share of its motion each point keeps.
    keep: Vec<f32>,
    /// Points found in a crossing this round.
    found: Vec<u32>,
}

impl GuardScratch {
    /// The points the last call held back: their velocity is their motion over the frame.
    pub fn held_back(&self) -> impl Iterator<Item = usize> + '_ {
        self.keep
            .iter()
            .enumerate()
            .filter(|(_, &k)| k < 1.0)
            .map(|(i, _)| i)
    }
}

/// What the guard holds the cloth to.
#[derive(Debug, Clone, Copy)]
pub struct GuardLimits<'a> {
    /// Whether the cloth must not pass through itself.
    pub layers: bool,
    /// The pole the cloth must not pass through, if solid.
    pub pole: Option<&'a PoleCapsule>,
    /// How far the pole moved over the frame, m.
    pub pole_shift: Vec3,
}

/// Take back motion until `x` has no crossing; `start` are the frame's start positions
/// (which have none). Points with `weights[i] == 0` are driven and keep their motion.
pub fn guard(
    (nx, ny): (usize, usize),
    edges: &[[u32; 2]],
    x: &mut Points,
    start: &Points,
    weights: &[f32],
    limits: GuardLimits<'_>,
    s: &mut GuardScratch,
) -> GuardCounts {
    let n = x.len();
    let mut counts = GuardCounts::default();
    s.keep.clear();
    s.keep.resize(n, 1.0);
    if nx < 2 || ny < 2 {
        return counts;
    }
    let shift = limits.pole_shift;
    s.end.copy_from(x);
    for round in 0..=ROUNDS {
        counts.rounds += 1;
        s.found.clear();
        if limits.layers {
            layer_crossings((nx, ny), x, s);
        }
        let layer_points = s.found.len();
        if let Some(pole) = limits.pole {
            pole_crossings(edges, x, pole, &mut s.found);
        }
        if std::env::var("DBG").is_ok() && !s.found.is_empty() {
            eprintln!("round {round}: {layer_points} layer points, {} with pole: {:?}", s.found.len(), &s.found[..s.found.len().min(12)]);
        }
        if round == 0 {
            counts.crossings = s.found.len() as u32;
        }
        if s.found.is_empty() {
            break;
        }
        // Past the rounds, every free point takes back all its motion: the cloth is its
        // start moved with the pole, which crosses nothing.
        let all = round >= ROUNDS;
        for k in 0..n {
            let hit = all || s.found.binary_search(&(k as u32)).is_ok();
            if !hit || weights[k] == 0.0 || s.keep[k] == 0.0 {
                continue;
            }
            s.keep[k] = if round < HALVINGS {
                0.5 * s.keep[k]
            } else {
                0.0
            };
            let from = start.get(k) + shift;
            x.set(k, from + (s.end.get(k) - from) * s.keep[k]);
        }
        if all {
            break;
        }
    }
    counts.held_back = s.keep.iter().filter(|&&k| k < 1.0).count() as u32;
    counts
}

/// Append to `s.found` (sorted, deduplicated) the points of every edge that crosses a
/// triangle sharing no point with it, among the patch pairs that may meet.
fn layer_crossings((nx, ny): (usize, usize), x: &Points, s: &mut GuardScratch) {
    s.patches.refit((nx, ny), x);
    s.patches.find_pairs(0.0);
    let mut found = std::mem::take(&mut s.found);
    let (mut near_a, mut near_b) = (std::mem::take(&mut s.near_a), std::mem::take(&mut s.near_b));
    let patches = &s.patches;
    for &[pa, pb] in &patches.pairs {
        let (a, b) = (&patches.list[pa as usize], &patches.list[pb as usize]);
        patches.cells_meeting(a, (b.lo, b.hi), 0.0, &mut near_a);
        if near_a.is_empty() {
            continue;
        }
        patches.cells_meeting(b, (a.lo, a.hi), 0.0, &mut near_b);
        for &(ia, ja, ca) in &near_a {
            let (lo, hi) = (patches.cell_lo[ca], patches.cell_hi[ca]);
            for &(ib, jb, cb) in &near_b {
                if (pa == pb && cb <= ca)
                    || lo.cmpgt(patches.cell_hi[cb]).any()
                    || patches.cell_lo[cb].cmpgt(hi).any()
                {
                    continue;
                }
                cell_pair((nx, ny), x, (ia, ja), (ib, jb), &mut found);
                cell_pair((nx, ny), x, (ib, jb), (ia, ja), &mut found);
            }
        }
    }
    found.sort_unstable();
    found.dedup();
    s.found = found;
    (s.near_a, s.near_b) = (near_a, near_b);
}

/// The edges cell `(i, j)` owns: its top, left and diagonal, and its bottom and right on the
/// grid's last row and column, so every edge of the grid has one owner.
fn cell_edges((nx, ny): (usize, usize), (i, j): (usize, usize)) -> ([[usize; 2]; 5], usize) {
    let q = j * nx + i;
    let mut e = [[q, q + 1], [q, q + nx], [q + 1, q + nx], [0, 0], [0, 0]];
    let mut count = 3;
    if j + 2 == ny {
        e[count] = [q + nx, q + nx + 1];
        count += 1;
    }
    if i + 2 == nx {
        e[count] = [q + 1, q + nx + 1];
        count += 1;
    }
    (e, count)
}

/// The edges of cell `from` against the triangles of cell `to`: the points of each pair
/// sharing no point that crosses go into `found`.
fn cell_pair(
    (nx, ny): (usize, usize),
    x: &Points,
    from: (usize, usize),
    to: (usize, usize),
    found: &mut Vec<u32>,
) {
    let (edges, count) = cell_edges((nx, ny), from);
    for tri in cell_triangles(nx, to.1 * nx + to.0) {
        let corners = x.get_n(tri);
        for &[p, q] in &edges[..count] {
            if tri.contains(&p) || tri.contains(&q) {
                continue;
            }
            if edge_crosses(x.get(p), x.get(q), corners) {
                found.extend([p, q].iter().chain(&tri).map(|&k| k as u32));
            }
        }
    }
}

fn orient(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

/// Whether segment `pq` passes through triangle `abc`, touching included (coplanar pairs,
/// which no motion of the cloth makes, are not).
fn edge_crosses(p: Vec3, q: Vec3, tri: [Vec3; 3]) -> bool {
    let (lo, hi) = (tri[0].min(tri[1]).min(tri[2]), tri[0].max(tri[1]).max(tri[2]));
    if p.min(q).cmpgt(hi).any() || p.max(q).cmplt(lo).any() {
        return false;
    }
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let (sp, sq) = (orient(a, b, c, p), orient(a, b, c, q));
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) || (sp == 0.0 && sq == 0.0) {
        return false;
    }
    let (u, v, w) = (orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a));
    (u >= 0.0 && v >= 0.0 && w >= 0.0) || (u <= 0.0 && v <= 0.0 && w <= 0.0)
}

/// Append to `found` (kept sorted and deduplicated) the points of every edge through the
/// pole's solid.
fn pole_crossings(edges: &[[u32; 2]], x: &Points, pole: &PoleCapsule, found: &mut Vec<u32>) {
    let before = found.len();
    let r = pole.radius * (1.0 - POLE_SLACK);
    let (fx, fz) = (pole.foot.x, pole.foot.z);
    let (bottom, top) = (pole.foot.y, pole.foot.y + pole.length);
    for &[a, b] in edges {
        let (p, q) = (x.get(a as usize), x.get(b as usize));
        if p.x.min(q.x) > fx + r
            || p.x.max(q.x) < fx - r
            || p.z.min(q.z) > fz + r
            || p.z.max(q.z) < fz - r
            || p.y.min(q.y) > top
            || p.y.max(q.y) < bottom
        {
            continue;
        }
        if segment_in_cylinder(p, q, pole, r) {
            found.extend([a, b]);
        }
    }
    if found.len() > before {
        found.sort_unstable();
        found.dedup();
    }
}

/// Whether segment `pq` comes nearer than `r` to the pole's axis within its height.
fn segment_in_cylinder(p: Vec3, q: Vec3, pole: &PoleCapsule, r: f32) -> bool {
    let (bottom, top) = (pole.foot.y, pole.foot.y + pole.length);
    let d = q - p;
    // The segment's part within the pole's height.
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    if d.y != 0.0 {
        let (ta, tb) = ((bottom - p.y) / d.y, (top - p.y) / d.y);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return false;
        }
    } else if p.y < bottom || p.y > top {
        return false;
    }
    let o = glam::Vec2::new(p.x - pole.foot.x, p.z - pole.foot.z);
    let e = glam::Vec2::new(d.x, d.z);
    let ee = e.length_squared();
    let t = if ee > 0.0 {
        (-o.dot(e) / ee).clamp(t0, t1)
    } else {
        t0
    };
    (o + e * t).length_squared() < r * r
}
