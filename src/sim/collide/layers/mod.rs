//! Self-collision: the cloth keeps its thickness between layers, so a folded or piled flag
//! never passes through itself.
//!
//! Broad phase: the grid is cut into square patches of [`PATCH`] cells. Each sub-step every
//! patch gets the box its triangles sweep through the sub-step (start and end positions,
//! grown by the thickness) and the cone of its cells' normals. Boxes are swept and pruned
//! along the widest axis. A patch next to another (or itself) is tested only if their
//! normals turn through more than [`CONE_LIMIT`]: a gently curved piece of cloth cannot
//! touch itself. Narrow phase: every point against every triangle of the other patch that
//! shares no grid neighbour with it, on the side the point was at the sub-step's start, so
//! a point that would cross a layer within one sub-step is put back on its own side.
//! Contacts are resolved once each in a fixed order (Gauss–Seidel), on one thread: the same
//! positions for any thread count.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{simd_kernel, Points};
pub(super) use crate::sim::mesh::cloth::cell_triangles;
use glam::Vec3;

mod boxes;
mod broad;
mod fit;
mod narrow;
use boxes::*;
use broad::*;
use fit::*;
use narrow::*;

/// Cells along each side of a broad-phase patch.
pub const PATCH: usize = 4;

/// Largest turn of the normals (radians, half-angle of their cone) over one patch, or two
/// touching patches, that is still taken as unable to touch itself.
pub const CONE_LIMIT: f32 = 1.0;

/// How far outside a triangle (in barycentric units) a point's projection may fall and
/// still be held off by it: closes the seams between neighbouring triangles, which tilt as
/// contacts move them, and gives the cloth's border a rim.
const BARY_SLACK: f32 = 0.2;

/// Point–triangle tests a sub-step may make per cloth point before the narrow phase stops:
/// three times what a flag folded flat onto itself needs.
pub const CANDIDATES_PER_POINT: usize = 20;

/// How far points may move (a share of the thickness) from where the last broad phase saw
/// them before it is made again: its boxes and cones allow for that much, so a hanging or
/// slowly swaying flag pays for one broad phase every few sub-steps, not every one.
pub const REUSE_MARGIN: f32 = 0.1;

/// The margin (a share of the thickness) self-collision's broad phase first tries while its
/// last found no patch pair: a cloth that meets nothing of itself (a streaming flag) keeps
/// it twice as long, and one that meets something is found by it all the same (its boxes
/// and cones allow for the wider motion), then gets the usual margin.
pub const WIDE_REUSE_MARGIN: f32 = 0.2;

/// Most broad phases made without the wide try after it failed: a cloth whose wide cones
/// pass the limit while the usual ones do not would otherwise pay for two broad phases
/// every other time (the default flag at frame 60 with the stages off does).
const WIDE_BACKOFF_MAX: u32 = 16;

/// How much more than the point's motion against a triangle its distance to the triangle's
/// plane may change for a sign change to count as a crossing (the rest is the triangle
/// turning).
const CROSSING_SLACK: f32 = 1.5;

/// Self-collision's knobs for one sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfContact {
    /// Distance kept between a point and a triangle of another layer, m.
    pub thickness: f32,
    /// Coulomb friction coefficient between layers.
    pub friction: f32,
    /// A held point that gives way to the cloth it presses into (a grabbed point): it moves
    /// here as a free one, since held still it would plough the points ahead of it along
    /// until their springs tear.
    pub yielding: Option<u32>,
}

impl SelfContact {
    /// Point `k`'s weight in this stage: its own, or 1 where it gives way.
    #[inline]
    fn weight(&self, weights: &[f32], k: usize) -> f32 {
        if self.yielding == Some(k as u32) {
            1.0
        } else {
            weights[k]
        }
    }
}

/// What the self-collision stage found in one sub-step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CollisionCounts {
    /// Patch pairs the broad phase passed on.
    pub patch_pairs: u32,
    /// Point–triangle pairs whose boxes overlapped.
    pub candidates: u32,
    /// Contacts that moved points.
    pub contacts: u32,
    /// The narrow phase stopped at its budget ([`CANDIDATES_PER_POINT`]).
    pub over_budget: bool,
    /// The last sub-step's broad phase still held (no point moved past its margin).
    pub reused: bool,
    /// Broad phases made this sub-step: none when one held, two when a wide try met
    /// something.
    pub broad_phases: u32,
}

#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Patch {
    /// Cells `c0.0..c1.0` across and `c0.1..c1.1` down.
    c0: (usize, usize),
    c1: (usize, usize),
    lo: Vec3,
    hi: Vec3,
    axis: Vec3,
    /// Half-angle of the normals' cone, radians (π when unknown).
    spread: f32,
}

/// Cells in a patch, at most.
const PATCH_CELLS: usize = PATCH * PATCH;

/// Up to a patch's cells with their boxes, one lane each, so a box meets them all in a
/// few vector compares: the narrow phase's target cells (their swept boxes grown by the
/// thickness), and untangling's. Lanes from `len` on hold empty boxes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Cells {
    /// Each lane's cell, as (column, row).
    pub(super) at: [(u32, u32); PATCH_CELLS],
    lo: [[f32; PATCH_CELLS]; 3],
    hi: [[f32; PATCH_CELLS]; 3],
    /// Lanes in use.
    len: usize,
}

impl Default for Cells {
    fn default() -> Self {
        Cells {
            at: [(0, 0); PATCH_CELLS],
            lo: [[f32::MAX; PATCH_CELLS]; 3],
            hi: [[f32::MIN; PATCH_CELLS]; 3],
            len: 0,
        }
    }
}

impl Cells {
    /// Start a new set, keeping the count of lanes the last one used for [`Cells::finish`].
    #[inline(always)]
    pub(super) fn begin(&mut self) -> usize {
        std::mem::replace(&mut self.len, 0)
    }

    /// Add cell `at` with box `[lo, hi]` in the next lane.
    #[inline(always)]
    pub(super) fn push(&mut self, at: (u32, u32), lo: Vec3, hi: Vec3) {
        self.at[self.len] = at;
        self.set(self.len, lo, hi);
        self.len += 1;
    }

    /// Empty the lanes the last set used past this one's (`was` from [`Cells::begin`]).
    #[inline(always)]
    pub(super) fn finish(&mut self, was: usize) {
        for c in self.len..was {
            self.set(c, Vec3::MAX, Vec3::MIN);
        }
    }

    /// Give lane `c` the box `[lo, hi]`.
    #[inline(always)]
    pub(super) fn set(&mut self, c: usize, lo: Vec3, hi: Vec3) {
        for a in 0..3 {
            (self.lo[a][c], self.hi[a][c]) = (lo[a], hi[a]);
        }
    }

    /// Which lanes' boxes meet the box `[lo, hi]`, as bits.
    #[inline(always)]
    pub(super) fn meeting(&self, lo: Vec3, hi: Vec3) -> u32 {
        let mut hits = [0u32; PATCH_CELLS];
        let (l, h) = (lo.to_array(), hi.to_array());
        for (c, hit) in hits.iter_mut().enumerate() {
            let mut ok = true;
            for a in 0..3 {
                ok &= (h[a] >= self.lo[a][c]) & (l[a] <= self.hi[a][c]);
            }
            *hit = (ok as u32) << c;
        }
        hits.iter().fold(0, |m, &b| m | b)
    }
}

/// The broad phase's hashed grid: each patch's extent and cell range, and the patches of
/// every hashed cell (`entries[starts[h]..starts[h + 1]]`).
#[derive(Debug, Clone, Default)]
struct HashGrid {
    sizes: Vec<f32>,
    ranges: Vec<(glam::IVec3, glam::IVec3)>,
    starts: Vec<u32>,
    fill: Vec<u32>,
    entries: Vec<u32>,
}

/// Scratch buffers of the self-collision stage; dropping them costs only a rebuild.
#[derive(Debug, Clone, Default)]
pub struct CollisionScratch {
    patches: Vec<Patch>,
    order: Vec<u32>,
    /// The axis `order` was sorted along.
    order_axis: usize,
    grid: HashGrid,
    pairs: Vec<[u32; 2]>,
    paths: PathBoxes,
    refit: RefitScratch,
    /// What the last broad phase saw and allows for: the grid, the positions, the
    /// thickness, and how far points may move from `seen` before it no longer holds.
    seen_grid: (usize, usize),
    seen: Points,
    seen_thickness: f32,
    /// The margin broad phases are made with here (untangling's own takes it too).
    margin: f32,
    /// How far points may move from `seen` while the last broad phase holds: `margin`, or
    /// the wide margin it was made with when that found no pair.
    keep: f32,
    /// Broad phases still to make without the wide try, and how many the last failed try
    /// set (doubled on each failure in a row, from 1 to [`WIDE_BACKOFF_MAX`]).
    wide_skip: u32,
    wide_backoff: u32,
}

/// The patch holding cell `(i, j)` of a grid `nx` points across, and the cell's lane in
/// that patch's [`Cells`] (row by row over the patch, as [`patches_of`] cuts it).
pub(super) fn cell_lane(nx: usize, (i, j): (usize, usize)) -> (usize, usize) {
    let cx = nx - 1;
    let width = PATCH.min(cx - (i / PATCH) * PATCH);
    (
        (j / PATCH) * cx.div_ceil(PATCH) + i / PATCH,
        (j % PATCH) * width + i % PATCH,
    )
}

/// Keep every point at least `contact.thickness` from the triangles of other layers.
///
/// `x` are the positions after this sub-step's other stages, `x0` those at its start;
/// points with `weights[i] == 0` do not move. Where a pair was already too close at the
/// start, that part of the push moves `x0` too, so resolving old overlap adds no speed:
/// contact never adds energy.
pub fn resolve_self_collisions(
    ctx: &StepContext,
    x: &mut Points,
    x0: &mut Points,
    contact: SelfContact,
    scratch: &mut CollisionScratch,
) -> CollisionCounts {
    let ((nx, ny), weights) = ((ctx.grid.nx, ctx.grid.ny), ctx.weights);
    let mut counts = CollisionCounts::default();
    if nx < 2 || ny < 2 {
        return counts;
    }
    counts.reused =
        scratch.seen_thickness == contact.thickness && scratch.covers((nx, ny), &[x, x0]);
    if !counts.reused {
        let margin = REUSE_MARGIN * contact.thickness;
        let wide = WIDE_REUSE_MARGIN * contact.thickness;
        // `pairs` still holds the last broad phase's (the narrow phase puts them back); a
        // first call, or one on a new mesh, has none to go by.
        let met_nothing = scratch.seen_grid == (nx, ny) && scratch.pairs.is_empty();
        let tried = met_nothing && scratch.wide_skip == 0;
        scratch.wide_skip = scratch.wide_skip.saturating_sub(1);
        let kept_wide = tried && {
            patch_pairs((nx, ny), (x, x0), (contact.thickness, wide), scratch);
            counts.broad_phases += 1;
            scratch.pairs.is_empty()
        };
        if !kept_wide {
            patch_pairs((nx, ny), (x, x0), (contact.thickness, margin), scratch);
            counts.broad_phases += 1;
        }
        scratch.margin = margin;
        // A wide try that met something where the usual margin then meets nothing is not
        // made again for the next 1, 2, 4, ... broad phases; one that held starts over.
        if kept_wide {
            scratch.wide_backoff = 0;
        } else if tried && scratch.pairs.is_empty() {
            scratch.wide_backoff = (scratch.wide_backoff * 2).clamp(1, WIDE_BACKOFF_MAX);
            scratch.wide_skip = scratch.wide_backoff;
        }
        scratch.seen_thickness = contact.thickness;
    }
    counts.patch_pairs = scratch.pairs.len() as u32;
    let pairs = std::mem::take(&mut scratch.pairs);
    if !pairs.is_empty() {
        scratch.paths.fill((nx, ny), x, x0, contact.thickness);
    }
    // A tangled cloth can make every patch meet every other: past this budget the sub-step
    // stops resolving rather than freezing the viewer for seconds.
    let budget = (CANDIDATES_PER_POINT * nx * ny) as u32;
    for &[a, b] in &pairs {
        if counts.candidates > budget {
            counts.over_budget = true;
            break;
        }
        let (a, b) = (a as usize, b as usize);
        let mut cloth = Layers {
            nx,
            ny,
            x: &mut *x,
            x0: &mut *x0,
            weights,
            contact,
        };
        narrow_phase(&mut cloth, a, b, scratch, &mut counts);
        if a != b {
            narrow_phase(&mut cloth, b, a, scratch, &mut counts);
        }
    }
    scratch.pairs = pairs;
    counts
}

/// The patch pairs that may meet, from boxes over the positions `x` and `x0` grown by
/// `grow`, and still while no point moves more than `margin` from `x`: self-collision's
/// broad phase, and untangling's when it needs its own.
pub(super) fn patch_pairs<'s>(
    (nx, ny): (usize, usize),
    (x, x0): (&Points, &Points),
    (grow, margin): (f32, f32),
    scratch: &'s mut CollisionScratch,
) -> (&'s [[u32; 2]], &'s [Patch]) {
    if scratch.patches.first().map(|p| p.c0) != Some((0, 0))
        || scratch.patches.last().map(|p| p.c1) != Some((nx - 1, ny - 1))
    {
        // A new mesh (or a first call) needs new patches.
        scratch.patches = patches_of(nx, ny);
    }
    refit(
        (nx, ny),
        (x, x0),
        (grow, margin),
        &mut scratch.patches,
        &mut scratch.refit,
    );
    (scratch.margin, scratch.keep) = (margin, margin);
    scratch.seen.copy_from(x);
    scratch.seen_grid = (nx, ny);
    broad_phase(scratch);
    (&scratch.pairs, &scratch.patches)
}

impl CollisionScratch {
    /// Whether the last broad phase still holds for the `grid`'s cloth at every one of the
    /// `at` positions: no point is further than its margin from where it saw them.
    pub(super) fn covers(&self, grid: (usize, usize), at: &[&Points]) -> bool {
        let n = grid.0 * grid.1;
        self.seen_grid == grid
            && self.seen.len() == n
            && at
                .iter()
                .all(|x| x.len() == n && within(x, &self.seen, self.keep))
    }

    /// The margin this stage's broad phases are made with, m: what untangling's own allows.
    pub(super) fn margin(&self) -> f32 {
        self.margin
    }

    /// The last broad phase's patch pairs, and the patches.
    pub(super) fn pairs_and_patches(&self) -> (&[[u32; 2]], &[Patch]) {
        (&self.pairs, &self.patches)
    }
}

impl Patch {
    /// The patch's cells: `c0.0..c1.0` across, `c0.1..c1.1` down.
    pub(super) fn cells(&self) -> ((usize, usize), (usize, usize)) {
        (self.c0, self.c1)
    }

    /// The patch's box.
    pub(super) fn bounds(&self) -> (Vec3, Vec3) {
        (self.lo, self.hi)
    }
}

#[cfg(test)]
mod tests;
