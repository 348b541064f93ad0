//! The window of a rebuild: the positions it was taken at, each point's motion bound, and the
//! pairs close enough for the response. Motion truncated to the bounds crosses nothing.

use super::geometry::{
    box_distance2, point_triangle_distance2, segment_segment, segment_segment_distance2,
};
use super::hash::{for_each_near, BoxHash};
use crate::sim::collide::PoleCapsule;
use crate::sim::kernels::lanes::Points;
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;

/// Share of its distance to the nearest other primitive that a point may move in a window
/// (below ½: both sides of a pair move).
pub const BOUND_SHARE: f32 = 0.45;
/// Share of its distance to the pole that a point may move relative to the pole in a window
/// (the pole's motion is known, so one side takes it all, less a margin).
pub const POLE_BOUND_SHARE: f32 = 0.9;
/// Distance, m, every bound keeps in reserve for the rounding of f32 positions about 1 m
/// from the origin.
const ROUNDING: f32 = 2.0e-6;
/// The hash's cells, in cells of the cloth: two, which visited the fewest boxes per query
/// on the hanging flag.
const CELL_SCALE: f32 = 2.0;

/// The radii a rebuild works with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// The query radius, m: pairs closer than this are gathered and bound the motion.
    pub query: f32,
}

/// The bounds of one window and what the response needs of it.
#[derive(Debug, Clone, Default)]
pub struct Window {
    valid: bool,
    /// The positions at the rebuild, m.
    pub(crate) x_det: Vec<Vec3>,
    /// The pole's foot at the rebuild: bounds hold in the frame that moves with the pole.
    pole_det: Vec3,
    /// Per point: how far it may move from `x_det` (relative to the pole), m.
    pub(crate) bound: Vec<f32>,
    /// Per point: whether it was truncated in this window (the pass then holds it).
    pub(crate) clipped: Vec<bool>,
    /// Per point: never truncated (held by the pole, which moves it with the window's frame).
    fixed: Vec<bool>,
    /// Point–triangle pairs within the query radius at the rebuild, grouped by point.
    pub(crate) point_triangle: Vec<[u32; 2]>,
    /// Cloth edges within the query radius of the pole at the rebuild.
    pub(crate) pole_edges: Vec<u32>,
    scratch: RebuildScratch,
}

/// What a rebuild reuses from the last: the hashes, boxes and per-point minima.
#[derive(Debug, Clone, Default)]
struct RebuildScratch {
    triangle_boxes: Vec<(Vec3, Vec3)>,
    edge_boxes: Vec<(Vec3, Vec3)>,
    triangles: BoxHash,
    edges: BoxHash,
    seen: Vec<u32>,
    near_self: Vec<f32>,
    near_pole: Vec<f32>,
}

fn segment_box(a: Vec3, b: Vec3) -> (Vec3, Vec3) {
    (a.min(b), a.max(b))
}

fn grow((lo, hi): (Vec3, Vec3), r: f32) -> (Vec3, Vec3) {
    (lo - Vec3::splat(r), hi + Vec3::splat(r))
}

impl Window {
    /// Whether the window holds bounds (false before the first rebuild and after
    /// [`Window::invalidate`]).
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// Forget the bounds: the next sub-step rebuilds (after a reset, a jump, a release).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// The motion bound of each point, m.
    pub fn bounds(&self) -> &[f32] {
        &self.bound
    }

    /// Gather the pairs within `reach.query` at positions `x` (which must cross nothing)
    /// and the pole `pole`, and bound every point's motion by them. Points in `fixed` move
    /// with the pole and are not truncated.
    pub fn rebuild(
        &mut self,
        grid: &ClothGrid,
        x: &Points,
        pole: &PoleCapsule,
        fixed: &[u32],
        reach: Reach,
    ) {
        let n = grid.len();
        let rq = reach.query;
        self.x_det.clear();
        self.x_det.extend((0..n).map(|i| x.get(i)));
        self.pole_det = pole.foot;
        self.fixed.clear();
        self.fixed.resize(n, false);
        fixed.iter().for_each(|&s| self.fixed[s as usize] = true);
        self.clipped.clear();
        self.clipped.resize(n, false);
        let s = &mut self.scratch;
        s.near_self.clear();
        s.near_self.resize(n, rq * rq);
        s.near_pole.clear();
        s.near_pole.resize(n, rq);
        gather_point_triangle(grid, &self.x_det, rq, s, &mut self.point_triangle);
        gather_edge_edge(grid, &self.x_det, rq, s);
        gather_pole(grid, &self.x_det, pole, rq, s, &mut self.pole_edges);
        self.bound.clear();
        self.bound
            .extend(s.near_self.iter().zip(&s.near_pole).map(|(&d2, &dp)| {
                let own = BOUND_SHARE * (d2.sqrt() - ROUNDING);
                let pole = POLE_BOUND_SHARE * (dp - ROUNDING);
                own.min(pole).max(0.0)
            }));
        self.valid = true;
    }

    /// Truncate every point's motion since the rebuild, measured relative to the pole (now
    /// at `pole_foot`), to its bound: each point moves back toward where the window began,
    /// along its motion. Returns how many points were truncated.
    pub fn truncate(&mut self, x: &mut Points, pole_foot: Vec3) -> usize {
        let shift = pole_foot - self.pole_det;
        let mut count = 0;
        for i in 0..self.x_det.len() {
            if self.fixed[i] {
                continue;
            }
            let centre = self.x_det[i] + shift;
            let u = x.get(i) - centre;
            let b = self.bound[i];
            let len2 = u.length_squared();
            if len2 > b * b {
                let len = len2.sqrt();
                x.set(i, centre + u * (b / len));
                self.clipped[i] = true;
                count += 1;
            }
        }
        count
    }
}

/// Every point against every triangle not holding it within `rq`: the pairs, and the
/// distance into each of the four points' minima.
fn gather_point_triangle(
    grid: &ClothGrid,
    p: &[Vec3],
    rq: f32,
    s: &mut RebuildScratch,
    pairs: &mut Vec<[u32; 2]>,
) {
    let tris = &grid.triangles;
    s.triangle_boxes.clear();
    s.triangle_boxes.extend(tris.iter().map(|t| {
        let [a, b, c] = t.map(|i| p[i as usize]);
        (a.min(b).min(c), a.max(b).max(c))
    }));
    s.triangles
        .build(&s.triangle_boxes, (CELL_SCALE * grid.cell).max(rq));
    s.seen.clear();
    s.seen.resize(tris.len().max(grid.edges.len()), u32::MAX);
    pairs.clear();
    let rq2 = rq * rq;
    let (boxes, seen, near) = (&s.triangle_boxes, &mut s.seen, &mut s.near_self);
    for (v, &x) in p.iter().enumerate() {
        for_each_near!(s.triangles, boxes, (x, x), rq, |t| {
            let tu = t as usize;
            if seen[tu] == v as u32 {
                continue;
            }
            seen[tu] = v as u32;
            let tri = tris[tu];
            if tri.contains(&(v as u32)) {
                continue;
            }
            let [a, b, c] = tri.map(|i| p[i as usize]);
            let d2 = point_triangle_distance2(x, a, b, c);
            if d2 < rq2 {
                pairs.push([v as u32, t]);
                for k in [v as u32, tri[0], tri[1], tri[2]] {
                    let m = &mut near[k as usize];
                    *m = m.min(d2);
                }
            }
        });
    }
}

/// Every edge against every edge sharing no point with it within `rq`: the distance into
/// each of the four points' minima.
fn gather_edge_edge(grid: &ClothGrid, p: &[Vec3], rq: f32, s: &mut RebuildScratch) {
    let edges = &grid.edges;
    s.edge_boxes.clear();
    s.edge_boxes.extend(
        edges
            .iter()
            .map(|&[a, b]| segment_box(p[a as usize], p[b as usize])),
    );
    s.edges
        .build(&s.edge_boxes, (CELL_SCALE * grid.cell).max(rq));
    s.seen.iter_mut().for_each(|k| *k = u32::MAX);
    let rq2 = rq * rq;
    let (boxes, seen, near) = (&s.edge_boxes, &mut s.seen, &mut s.near_self);
    for (k, &[a, b]) in edges.iter().enumerate() {
        let (pa, pb) = (p[a as usize], p[b as usize]);
        for_each_near!(s.edges, boxes, boxes[k], rq, |e| {
            let eu = e as usize;
            if eu <= k || seen[eu] == k as u32 {
                continue;
            }
            seen[eu] = k as u32;
            let [c, d] = edges[eu];
            if c == a || c == b || d == a || d == b {
                continue;
            }
            let d2 = segment_segment_distance2(pa, pb, p[c as usize], p[d as usize]);
            if d2 < rq2 {
                for i in [a, b, c, d] {
                    let m = &mut near[i as usize];
                    *m = m.min(d2);
                }
            }
        });
    }
}

/// Every edge within `rq` of the pole's surface: listed for the response, and its gap into
/// both points' pole minima (an edge already through the pole bounds nothing, so that it
/// may come out).
fn gather_pole(
    grid: &ClothGrid,
    p: &[Vec3],
    pole: &PoleCapsule,
    rq: f32,
    s: &mut RebuildScratch,
    pole_edges: &mut Vec<u32>,
) {
    pole_edges.clear();
    let (foot, top) = pole_axis(pole);
    let reach = pole.radius + rq;
    let pole_box = grow((foot, top), reach);
    for (k, &[a, b]) in grid.edges.iter().enumerate() {
        let (pa, pb) = (p[a as usize], p[b as usize]);
        if box_distance2(segment_box(pa, pb), pole_box) > 0.0 {
            continue;
        }
        let gap = segment_segment_distance2(pa, pb, foot, top).sqrt() - pole.radius;
        if gap < rq {
            pole_edges.push(k as u32);
            if gap > 0.0 {
                for i in [a, b] {
                    let m = &mut s.near_pole[i as usize];
                    *m = m.min(gap);
                }
            }
        }
    }
}

/// The pole's axis, foot to top.
pub(crate) fn pole_axis(pole: &PoleCapsule) -> (Vec3, Vec3) {
    (pole.foot, pole.foot + Vec3::Y * pole.length)
}

/// The nearest points of segment `ab` and the pole's axis: the parameter on `ab`, and the
/// point on the axis.
pub(crate) fn nearest_on_axis(a: Vec3, b: Vec3, pole: &PoleCapsule) -> (f32, Vec3) {
    let (foot, top) = pole_axis(pole);
    let (s, t) = segment_segment(a, b, foot, top);
    (s, foot.lerp(top, t))
}
