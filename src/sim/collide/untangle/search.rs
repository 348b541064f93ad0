//! The search for new crossings after a round of zones, and the nudge off planes a point
//! lands on exactly.
use super::*;

/// The parts of [`UntangleScratch`] a round's search for new crossings works in: all but
/// the broad phase it searches over.
pub(super) struct Search<'s> {
    pub(super) zones: &'s Zones,
    pub(super) boxed: &'s mut [bool],
    pub(super) lanes: &'s mut [Cells],
    pub(super) cell_lo: &'s mut [Vec3],
    pub(super) cell_hi: &'s mut [Vec3],
    pub(super) cell_normals: &'s mut [[Vec3; 2]],
    pub(super) cell_seen: &'s mut [u32],
    pub(super) call: u32,
    pub(super) found: &'s mut Vec<[u32; 5]>,
}

impl Search<'_> {
    /// Every new crossing between the cells of the patch pairs where a zone moved (all, the
    /// first round) into `found`: each patch's cell boxes brought up to date when first
    /// needed, then the cells of each that meet the other's box tested in lanes.
    pub(super) fn find(
        self,
        nx: usize,
        (x, start): (&Points, &Points),
        pairs: &[[u32; 2]],
        patches: &[Patch],
    ) {
        let q = self;
        for &[a, b] in pairs {
            let (a, b) = (a as usize, b as usize);
            if !(q.zones.dirty_patches[a] || q.zones.dirty_patches[b]) {
                continue;
            }
            for p in [a, b] {
                if !std::mem::replace(&mut q.boxed[p], true) {
                    let ((i0, j0), (i1, j1)) = patches[p].cells();
                    let lanes = &mut q.lanes[p];
                    let was = lanes.begin();
                    for j in j0..j1 {
                        for i in i0..i1 {
                            let c = j * (nx - 1) + i;
                            (q.cell_lo[c], q.cell_hi[c]) = cell_box(nx, x, j * nx + i);
                            lanes.push((i as u32, j as u32), q.cell_lo[c], q.cell_hi[c]);
                        }
                    }
                    lanes.finish(was);
                }
            }
            // The cells of each patch that meet the other's box, as lanes.
            let (lanes_a, lanes_b) = (&q.lanes[a], &q.lanes[b]);
            let near_a = lanes_a.meeting(patches[b].bounds().0, patches[b].bounds().1);
            if near_a == 0 {
                continue;
            }
            let near_b = lanes_b.meeting(patches[a].bounds().0, patches[a].bounds().1);
            let cell_of = |lanes: &Cells, lane: usize| {
                let (i, j) = lanes.at[lane];
                (i as usize, j as usize)
            };
            let mut dirty_b = 0u32;
            let mut left = near_b;
            while left != 0 {
                let lane = left.trailing_zeros() as usize;
                left &= left - 1;
                let (i, j) = cell_of(lanes_b, lane);
                dirty_b |= u32::from(q.zones.dirty[j * (nx - 1) + i]) << lane;
            }
            let mut left_a = near_a;
            while left_a != 0 {
                let k = left_a.trailing_zeros() as usize;
                left_a &= left_a - 1;
                let at_a = cell_of(lanes_a, k);
                let ca = at_a.1 * (nx - 1) + at_a.0;
                let mut hits = lanes_b.meeting(q.cell_lo[ca], q.cell_hi[ca]) & near_b;
                if !q.zones.dirty[ca] {
                    hits &= dirty_b;
                }
                if a == b {
                    // The same cells in the same order: each pair once, as (earlier, later).
                    hits &= u32::MAX << (k + 1);
                }
                while hits != 0 {
                    let lane = hits.trailing_zeros() as usize;
                    hits &= hits - 1;
                    let at_b = cell_of(lanes_b, lane);
                    if gently_curved(nx, x, (at_a, at_b), q.call, q.cell_normals, q.cell_seen) {
                        continue;
                    }
                    let (qa, qb) = (at_a.1 * nx + at_a.0, at_b.1 * nx + at_b.0);
                    new_crossings(nx, x, start, qa, qb, q.found);
                    new_crossings(nx, x, start, qb, qa, q.found);
                }
            }
        }
    }
}

/// How near a triangle's plane (or an edge to a side's line) counts as in it, m; a nudge
/// puts the point twice that far off it: far above rounding, far below anything seen.
pub(super) const NUDGE: f32 = 1.0e-5;

/// Undo crossings that rounding made, where the start lay in the triangle's plane or on its
/// side: an edge end within [`NUDGE`] of the triangle's plane goes to the side its other end
/// is on (or, if it is driven, the triangle's free corners the other way), and an edge
/// within it of a side's line goes across that line to the triangle's outside. The sides
/// come from the end positions alone: a start that lay in the plane has no side to trust.
/// Returns whether any point moved.
pub(super) fn nudge_off_planes(
    nx: usize,
    ny: usize,
    x: &mut Points,
    weights: &[f32],
    found: &[[u32; 5]],
    zones: &mut Zones,
) -> bool {
    let mut moved = false;
    for group in found {
        let [p, q, a, b, c] = group.map(|k| k as usize);
        let tri = x.get_n([a, b, c]);
        let normal = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero();
        // The end nearer the plane goes to the side of the other end: then the edge cannot
        // meet the triangle, whichever side a start that lay in the plane was taken on.
        let d = [p, q].map(|k| (x.get(k) - tri[0]).dot(normal));
        let near = usize::from(d[1].abs() < d[0].abs());
        let (k, d_near, d_far) = ([p, q][near], d[near], d[1 - near]);
        if d_near.abs() < NUDGE && d_far.abs() >= NUDGE {
            // The point goes, or where it is driven the triangle's free corners go.
            let push = normal * (d_far.signum() * 2.0 * NUDGE - d_near);
            let (pushed, by) = if weights[k] > 0.0 {
                (&[k][..], push)
            } else {
                (&[a, b, c][..], -push)
            };
            for &m in pushed.iter().filter(|&&m| weights[m] > 0.0) {
                x.set(m, x.get(m) + by);
                zones.mark(nx, ny, m);
                moved = true;
            }
        }
        // The edge through one of the triangle's sides (their lines within NUDGE): the
        // edge goes across that side's line to the triangle's outside, the side the other way.
        for (u, w, o) in [(a, b, c), (b, c, a), (c, a, b)] {
            let (dp, dq) = (x.get(p), x.get(q));
            let g = (dq - dp).cross(x.get(w) - x.get(u)).normalize_or_zero();
            let dist = (x.get(u) - dp).dot(g);
            // The third corner's side of the side's line: an edge line with `dist` of that
            // sign lies beyond the line from it, outside the triangle.
            let outside = (x.get(o) - x.get(u)).dot(g);
            if g == Vec3::ZERO || dist.abs() >= NUDGE || outside == 0.0 {
                continue;
            }
            let push = g * (outside.signum() * 2.0 * NUDGE - dist);
            let free = |pair: [usize; 2]| pair.iter().any(|&m| weights[m] > 0.0);
            let (edge, side) = (free([p, q]), free([u, w]));
            let share = if edge && side { 0.5 } else { 1.0 };
            for (m, by) in [(p, -push), (q, -push), (u, push), (w, push)] {
                if weights[m] > 0.0 {
                    x.set(m, x.get(m) + by * share);
                    zones.mark(nx, ny, m);
                    moved = true;
                }
            }
        }
    }
    moved
}
