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

use crate::sim::kernels::lanes::{simd_kernel, Points};
use glam::Vec3;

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

/// The boxes each point's and each cell's corners' paths span this sub-step (from `x0` to
/// `x`), kept up to date as contacts move points: the narrow phase meets a patch pair's
/// points and cells against them, hundreds of times a sub-step for a folded flag, where
/// reading the corners anew each time was most of its cost. A patch's boxes are also kept
/// as lanes, once a pair first asks for them, so a pair's points and cells meet a box in a
/// few vector compares rather than a loop over each.
#[derive(Debug, Clone, Default)]
struct PathBoxes {
    /// Per point: least and greatest corner of its path's box.
    point: Vec<[Vec3; 2]>,
    /// Per cell: the box over its four corners' paths.
    cell: Vec<[Vec3; 2]>,
    /// Per patch: its owned points' boxes and its cells' boxes grown by `grow`, as lanes;
    /// current where `built` holds this call's stamp.
    lanes: Vec<PatchLanes>,
    built: Vec<u32>,
    call: u32,
    /// How far cell boxes are grown in the lanes (the thickness), m.
    grow: f32,
    grid: (usize, usize),
}

/// One patch's boxes as lanes: the points it owns ([`owned`], row by row) and its cells
/// grown by the thickness (row by row, as [`patches_of`] cuts them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PatchLanes {
    points: PointLanes,
    cells: Cells,
}

/// Lanes of [`PointLanes`]: the most points a patch owns (its cells' corners where it ends
/// the grid), rounded up to whole vectors, and no more than a `u32` has bits.
const POINT_LANES: usize = 32;
const _: () = assert!((PATCH + 1) * (PATCH + 1) <= POINT_LANES);

/// A patch's points' path boxes, one lane each; unused lanes hold empty boxes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PointLanes {
    lo: [[f32; POINT_LANES]; 3],
    hi: [[f32; POINT_LANES]; 3],
}

impl Default for PointLanes {
    fn default() -> Self {
        PointLanes {
            lo: [[f32::MAX; POINT_LANES]; 3],
            hi: [[f32::MIN; POINT_LANES]; 3],
        }
    }
}

impl PointLanes {
    /// Give lane `c` the box `[lo, hi]`.
    #[inline(always)]
    fn set(&mut self, c: usize, [lo, hi]: [Vec3; 2]) {
        for a in 0..3 {
            (self.lo[a][c], self.hi[a][c]) = (lo[a], hi[a]);
        }
    }

    /// Which lanes' boxes are not apart from the box `[lo, hi]`, as bits.
    #[inline(always)]
    fn meeting(&self, lo: Vec3, hi: Vec3) -> u32 {
        let mut hits = [0u32; POINT_LANES];
        let (l, h) = (lo.to_array(), hi.to_array());
        for (c, hit) in hits.iter_mut().enumerate() {
            let mut apart = false;
            for a in 0..3 {
                apart |= (self.hi[a][c] < l[a]) | (self.lo[a][c] > h[a]);
            }
            *hit = (!apart as u32) << c;
        }
        hits.iter().fold(0, |m, &b| m | b)
    }

    /// The box round the lanes in `mask`.
    #[inline(always)]
    fn union(&self, mask: u32) -> (Vec3, Vec3) {
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        let mut left = mask;
        while left != 0 {
            let c = left.trailing_zeros() as usize;
            left &= left - 1;
            for a in 0..3 {
                lo[a] = lo[a].min(self.lo[a][c]);
                hi[a] = hi[a].max(self.hi[a][c]);
            }
        }
        (Vec3::from_array(lo), Vec3::from_array(hi))
    }
}

impl PathBoxes {
    /// Every point's and cell's box, for cell lanes grown by `grow`; no patch's lanes yet.
    fn fill(&mut self, (nx, ny): (usize, usize), x: &Points, x0: &Points, grow: f32) {
        self.point.clear();
        self.point.extend((0..nx * ny).map(|p| {
            let (a, b) = (x.get(p), x0.get(p));
            [a.min(b), a.max(b)]
        }));
        self.cell.clear();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let cell = self.cell_of(nx, j * nx + i);
                self.cell.push(cell);
            }
        }
        let patches = (nx - 1).div_ceil(PATCH) * (ny - 1).div_ceil(PATCH);
        if self.built.len() != patches || self.call == u32::MAX {
            self.built.clear();
            self.built.resize(patches, 0);
            self.call = 0;
        }
        self.lanes.resize(patches, PatchLanes::default());
        self.call += 1;
        (self.grow, self.grid) = (grow, (nx, ny));
    }

    /// The lanes of patch `k` (`patch`), made from the boxes if this call has not yet.
    #[inline(always)]
    fn patch_lanes(&mut self, k: usize, patch: &Patch) -> &PatchLanes {
        if self.built[k] != self.call {
            self.built[k] = self.call;
            let (nx, ny) = self.grid;
            let grow = Vec3::splat(self.grow);
            let lanes = &mut self.lanes[k];
            lanes.points = PointLanes::default();
            let mut lane = 0;
            for j in owned(patch.c0.1, patch.c1.1, ny - 1) {
                for i in owned(patch.c0.0, patch.c1.0, nx - 1) {
                    lanes.points.set(lane, self.point[j * nx + i]);
                    lane += 1;
                }
            }
            let was = lanes.cells.begin();
            for j in patch.c0.1..patch.c1.1 {
                for i in patch.c0.0..patch.c1.0 {
                    let [lo, hi] = self.cell[j * (nx - 1) + i];
                    lanes.cells.push((i as u32, j as u32), lo - grow, hi + grow);
                }
            }
            lanes.cells.finish(was);
        }
        &self.lanes[k]
    }

    /// The patch owning point `(i, j)`, and its lane there.
    fn point_lane(&self, (i, j): (usize, usize)) -> (usize, usize) {
        let (nx, ny) = self.grid;
        let (cx, cy) = (nx - 1, ny - 1);
        let (cols, rows) = (cx.div_ceil(PATCH), cy.div_ceil(PATCH));
        let (pi, pj) = ((i / PATCH).min(cols - 1), (j / PATCH).min(rows - 1));
        let width = owned(pi * PATCH, ((pi + 1) * PATCH).min(cx), cx).len();
        (pj * cols + pi, (j - pj * PATCH) * width + (i - pi * PATCH))
    }

    /// The box over the paths of the corners of the cell with top-left point `q`.
    #[inline(always)]
    fn cell_of(&self, nx: usize, q: usize) -> [Vec3; 2] {
        let c = [q, q + 1, q + nx, q + nx + 1].map(|k| self.point[k]);
        [
            c[0][0].min(c[1][0]).min(c[2][0]).min(c[3][0]),
            c[0][1].max(c[1][1]).max(c[2][1]).max(c[3][1]),
        ]
    }

    /// The boxes again after a contact moved `points`: theirs and their cells', and the
    /// lanes made this call that hold them.
    fn moved(&mut self, (nx, ny): (usize, usize), x: &Points, x0: &Points, points: [usize; 4]) {
        let grow = Vec3::splat(self.grow);
        for p in points {
            let (a, b) = (x.get(p), x0.get(p));
            self.point[p] = [a.min(b), a.max(b)];
            let (k, lane) = self.point_lane((p % nx, p / nx));
            if self.built[k] == self.call {
                self.lanes[k].points.set(lane, self.point[p]);
            }
        }
        for p in points {
            let (i, j) = (p % nx, p / nx);
            for cj in j.saturating_sub(1)..j.min(ny - 2) + 1 {
                for ci in i.saturating_sub(1)..i.min(nx - 2) + 1 {
                    let [lo, hi] = self.cell_of(nx, cj * nx + ci);
                    self.cell[cj * (nx - 1) + ci] = [lo, hi];
                    let (k, lane) = cell_lane(nx, (ci, cj));
                    if self.built[k] == self.call {
                        self.lanes[k].cells.set(lane, lo - grow, hi + grow);
                    }
                }
            }
        }
    }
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

fn patches_of(nx: usize, ny: usize) -> Vec<Patch> {
    let (cx, cy) = (nx - 1, ny - 1);
    let mut out = Vec::new();
    for j in (0..cy).step_by(PATCH) {
        for i in (0..cx).step_by(PATCH) {
            out.push(Patch {
                c0: (i, j),
                c1: ((i + PATCH).min(cx), (j + PATCH).min(cy)),
                ..Patch::default()
            });
        }
    }
    out
}

/// The points a patch owns: its cells' top-left corners, plus the last column and row
/// where the patch ends the grid, so every point belongs to exactly one patch.
fn owned(c0: usize, c1: usize, cells: usize) -> std::ops::Range<usize> {
    c0..if c1 == cells { c1 + 1 } else { c1 }
}

/// Keep every point at least `contact.thickness` from the triangles of other layers.
///
/// `x` are the positions after this sub-step's other stages, `x0` those at its start;
/// points with `weights[i] == 0` do not move. Where a pair was already too close at the
/// start, that part of the push moves `x0` too, so resolving old overlap adds no speed:
/// contact never adds energy.
pub fn resolve_self_collisions(
    (nx, ny): (usize, usize),
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    contact: SelfContact,
    scratch: &mut CollisionScratch,
) -> CollisionCounts {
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

simd_kernel! {
/// Whether every point of `x` is within `reach` of the same point of `y` (false for a
/// non-finite point).
fn within(x: &Points, y: &Points, reach: f32) -> bool {
    let n = x.len();
    let (xs, ys, zs) = (&x.x[..n], &x.y[..n], &x.z[..n]);
    let (xr, yr, zr) = (&y.x[..n], &y.y[..n], &y.z[..n]);
    let reach2 = reach * reach;
    let mut inside = 1u32;
    for i in 0..n {
        let (dx, dy, dz) = (xs[i] - xr[i], ys[i] - yr[i], zs[i] - zr[i]);
        // A NaN distance compares false: not within.
        inside &= (dx * dx + dy * dy + dz * dz <= reach2) as u32;
    }
    inside == 1
}
}

/// Buffers of the refit: per cell normals, per column extremes and sums.
#[derive(Debug, Clone, Default)]
struct RefitScratch {
    /// The normals of each cell's two triangles (a cell's own normal, across its diagonals,
    /// misses a cell folded along one).
    normals: [[Vec<f32>; 3]; 2],
    /// Per cell, the sine of the most its triangles' normals can turn while no corner moves
    /// further than the margin (at least 1: any turn).
    turns: Vec<f32>,
    band_lo: [Vec<f32>; 3],
    band_hi: [Vec<f32>; 3],
    band_sum: [Vec<f32>; 3],
    band_axis: [Vec<f32>; 3],
    band_cos: Vec<f32>,
}

simd_kernel! {
/// Each patch's swept box and normal cone, in whole-row loops the compiler vectorises.
fn refit(
    grid: (usize, usize),
    positions: (&Points, &Points),
    grow: (f32, f32),
    patches: &mut [Patch],
    r: &mut RefitScratch,
) {
    let (nx, ny) = grid;
    let ((x, x0), (thickness, margin)) = (positions, grow);
    let n = nx * ny;
    let (cx, cy) = (nx - 1, ny - 1);
    let now = [&x.x[..n], &x.y[..n], &x.z[..n]];
    let then = [&x0.x[..n], &x0.y[..n], &x0.z[..n]];
    for a in 0..3 {
        for normal in &mut r.normals {
            normal[a].resize(cx * cy, 0.0);
        }
        for v in [&mut r.band_lo[a], &mut r.band_hi[a]] {
            v.resize(nx, 0.0);
        }
        for v in [&mut r.band_sum[a], &mut r.band_axis[a]] {
            v.resize(cx, 0.0);
        }
    }
    r.band_cos.resize(cx, 0.0);
    // The cell's triangles as offsets from its top-left point.
    let [first, second] = &mut r.normals;
    let [t1, t2] = cell_triangles(nx, 0);
    // Normals and turns share each triangle's edges and area: one pass over the cells.
    r.turns.clear();
    r.turns.resize(cx * cy, 0.0);
    normals_and_turns(now, nx, ny, t1, margin, first, &mut r.turns);
    normals_and_turns(now, nx, ny, t2, margin, second, &mut r.turns);
    let grow = Vec3::splat(thickness + margin);
    let across = cx.div_ceil(PATCH);
    for band in patches.chunks_mut(across) {
        fit_band(band, r, (now, then), nx, grow);
    }
    if margin > 0.0 {
        for p in patches.iter_mut() {
            let mut most_turn = 0.0f32;
            for j in p.c0.1..p.c1.1 {
                for &t in &r.turns[j * cx + p.c0.0..j * cx + p.c1.0] {
                    most_turn = most(most_turn, t);
                }
            }
            // A cone already past π/2 plus any turn is no cone at all.
            p.spread = if most_turn < 1.0 {
                (p.spread + most_turn.asin()).min(std::f32::consts::PI)
            } else {
                std::f32::consts::PI
            };
        }
    }
}
}

/// Unit normals of one of the triangles of every cell (0 when degenerate), the triangle
/// given as offsets from its cell's top-left point: its corner and its two edges' ends; and
/// `turns` raised to the sine of the most its normal can turn while no corner moves more
/// than `reach`: the edges' cross product `c` changes by at most `2r(|e1| + |e2|) + 4r²`
/// (1 or more: any turn, and for a degenerate triangle).
#[inline(always)]
fn normals_and_turns(
    now: [&[f32]; 3],
    nx: usize,
    ny: usize,
    tri: [usize; 3],
    reach: f32,
    normal: &mut [Vec<f32>; 3],
    turns: &mut [f32],
) {
    let (cx, cy) = (nx - 1, ny - 1);
    for j in 0..cy {
        let top = j * nx;
        let cells = j * cx..(j + 1) * cx;
        let [nx_, ny_, nz_] = normal;
        let (nxs, nys, nzs) = (
            &mut nx_[cells.clone()],
            &mut ny_[cells.clone()],
            &mut nz_[cells.clone()],
        );
        let out = &mut turns[cells];
        for i in 0..cx {
            let [d1, d2, c] = triangle_edges(now, top + i, tri);
            let len2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
            let area2 = len2.sqrt();
            let inv = if len2 > 0.0 { 1.0 / area2 } else { 0.0 };
            nxs[i] = c[0] * inv;
            nys[i] = c[1] * inv;
            nzs[i] = c[2] * inv;
            let l1 = (d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]).sqrt();
            let l2 = (d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]).sqrt();
            let change = 2.0 * reach * (l1 + l2) + 4.0 * reach * reach;
            // `change >= area2` (a degenerate triangle included) reads as 1: any turn.
            let sine = if change < area2 { change / area2 } else { 1.0 };
            // `f32::max`, not `most`: a select of the stored value compiles to a masked store
            // (`vmaskmovps`), slow on AMD. Neither is NaN or −0 here, so the two agree.
            out[i] = out[i].max(sine);
        }
    }
}

/// The two edges of the triangle of the cell with top-left point `q`, from its corner to
/// its edges' ends (offsets as in [`normals_and_turns`]), and their cross product.
#[inline(always)]
fn triangle_edges(now: [&[f32]; 3], q: usize, [o, e1, e2]: [usize; 3]) -> [[f32; 3]; 3] {
    // Written out: `[_; 3]::map` is not always inlined, and this loop must vectorise.
    let (a, b, c) = (q + o, q + e1, q + e2);
    let d1 = [
        now[0][b] - now[0][a],
        now[1][b] - now[1][a],
        now[2][b] - now[2][a],
    ];
    let d2 = [
        now[0][c] - now[0][a],
        now[1][c] - now[1][a],
        now[2][c] - now[2][a],
    ];
    let c = [
        d1[1] * d2[2] - d1[2] * d2[1],
        d1[2] * d2[0] - d1[0] * d2[2],
        d1[0] * d2[1] - d1[1] * d2[0],
    ];
    [d1, d2, c]
}

/// The smaller of two finite numbers, as one `minps` (`f32::min` also orders NaNs, which
/// keeps these loops from vectorising well; positions here are finite).
#[inline(always)]
fn least(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// The larger of two finite numbers (see [`least`]).
#[inline(always)]
fn most(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// The box, axis and cone of each patch of one band of patch rows, from the positions now
/// and at the sub-step's start.
#[inline(always)]
fn fit_band(
    band: &mut [Patch],
    r: &mut RefitScratch,
    (now, then): ([&[f32]; 3], [&[f32]; 3]),
    nx: usize,
    grow: Vec3,
) {
    let cx = nx - 1;
    let (j0, j1) = (band[0].c0.1, band[0].c1.1);
    for a in 0..3 {
        r.band_lo[a].fill(f32::MAX);
        r.band_hi[a].fill(f32::MIN);
        let (lo, hi) = (&mut r.band_lo[a][..nx], &mut r.band_hi[a][..nx]);
        for j in j0..=j1 {
            let row = j * nx..(j + 1) * nx;
            let (p, q) = (&now[a][row.clone()][..nx], &then[a][row][..nx]);
            for i in 0..nx {
                lo[i] = lo[i].min(p[i].min(q[i]));
                hi[i] = hi[i].max(p[i].max(q[i]));
            }
        }
        r.band_sum[a].fill(0.0);
        for normal in &r.normals {
            for j in j0..j1 {
                for (b, &v) in r.band_sum[a]
                    .iter_mut()
                    .zip(&normal[a][j * cx..(j + 1) * cx])
                {
                    *b += v;
                }
            }
        }
    }
    for p in band.iter_mut() {
        let (mut lo, mut hi, mut sum) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN), Vec3::ZERO);
        for a in 0..3 {
            let span = p.c0.0..p.c1.0 + 1;
            lo[a] = r.band_lo[a][span.clone()]
                .iter()
                .fold(lo[a], |m, &v| least(m, v));
            hi[a] = r.band_hi[a][span].iter().fold(hi[a], |m, &v| most(m, v));
            sum[a] = r.band_sum[a][p.c0.0..p.c1.0].iter().sum();
        }
        p.lo = lo - grow;
        p.hi = hi + grow;
        p.axis = sum.normalize_or_zero();
        for a in 0..3 {
            r.band_axis[a][p.c0.0..p.c1.0].fill(p.axis[a]);
        }
    }
    // The least cosine between a triangle's normal and its patch's axis, per column.
    r.band_cos.fill(1.0);
    for normal in &r.normals {
        for j in j0..j1 {
            let cells = j * cx..(j + 1) * cx;
            let (nx_, ny_, nz_) = (
                &normal[0][cells.clone()],
                &normal[1][cells.clone()],
                &normal[2][cells],
            );
            let [ax, ay, az] = &r.band_axis;
            for i in 0..cx {
                let dot = nx_[i] * ax[i] + ny_[i] * ay[i] + nz_[i] * az[i];
                r.band_cos[i] = r.band_cos[i].min(dot);
            }
        }
    }
    for p in band.iter_mut() {
        let cos = r.band_cos[p.c0.0..p.c1.0]
            .iter()
            .fold(1.0f32, |m, &c| least(m, c));
        p.spread = if p.axis == Vec3::ZERO {
            std::f32::consts::PI
        } else {
            fast_acos(cos)
        };
    }
}

/// Which side of the triangle (as it was at the sub-step's start, corners `c0`) the point
/// started on, as a sign against today's normal `n`, and how far from it. A point that came from
/// beyond the triangle's edges cannot have crossed it: it keeps the side `d1` says, at the
/// thickness `t`.
fn start_side(start: Vec3, c0: [Vec3; 3], n: Vec3, d1: f32, t: f32) -> (f32, f32) {
    let here = if d1 < 0.0 { -1.0 } else { 1.0 };
    match project(start, c0) {
        Some((b0, n0)) if inside(b0) => {
            let b0 = clamp_bary(b0);
            let q0 = c0[0] * b0[0] + c0[1] * b0[1] + c0[2] * b0[2];
            let d0 = (start - q0).dot(n0);
            if d0.abs() > 1.0e-9 {
                (d0.signum() * n0.dot(n).signum(), d0.abs())
            } else {
                (here, 0.0)
            }
        }
        _ => (here, t),
    }
}

/// One point–triangle contact once resolved: where on the triangle, the push's direction,
/// its depth and the pair's summed inverse weights.
struct Touch {
    bary: [f32; 3],
    normal: Vec3,
    depth: f32,
    denom: f32,
}

/// Coulomb friction: the sliding of `p` over the triangle this sub-step, cut by μ · depth.
fn rub(
    x: &mut Points,
    x0: &Points,
    weights: &[f32],
    p: usize,
    tri: [usize; 3],
    touch: &Touch,
    friction: f32,
) {
    let Touch {
        bary,
        normal,
        depth,
        denom,
    } = *touch;
    let wp = weights[p];
    let wt = tri.map(|k| weights[k]);
    let slide = (x.get(p) - x0.get(p))
        - tri
            .iter()
            .zip(bary)
            .map(|(&k, u)| (x.get(k) - x0.get(k)) * u)
            .sum::<Vec3>();
    let tangential = slide - normal * slide.dot(normal);
    let len = tangential.length();
    if len > 0.0 {
        let cut = (friction * depth / len).min(1.0);
        let mu = cut / denom;
        x.set(p, x.get(p) - tangential * (wp * mu));
        for (c, &k) in tri.iter().enumerate() {
            x.set(k, x.get(k) + tangential * (wt[c] * bary[c] * mu));
        }
    }
}

/// `acos` to within 1e-4 rad (Abramowitz and Stegun 4.4.45), a tenth of the library's
/// cost: cones need no more.
fn fast_acos(x: f32) -> f32 {
    let a = least(x.abs(), 1.0);
    let r =
        (1.0 - a).sqrt() * (1.570_728_8 + a * (-0.212_114_4 + a * (0.074_261 - 0.018_729_3 * a)));
    if x >= 0.0 {
        r
    } else {
        std::f32::consts::PI - r
    }
}

/// Whether patches `a` and `b` are the same or touch (share cells' corners or neighbours).
fn touching(a: &Patch, b: &Patch) -> bool {
    a.c0.0 <= b.c1.0 + 1 && b.c0.0 <= a.c1.0 + 1 && a.c0.1 <= b.c1.1 + 1 && b.c0.1 <= a.c1.1 + 1
}

/// Half-angle of a cone holding the cones of `a` and `b`.
fn union_spread(a: &Patch, b: &Patch) -> f32 {
    let between = fast_acos(a.axis.dot(b.axis));
    a.spread
        .max(b.spread)
        .max((between + a.spread + b.spread) * 0.5)
}

/// Call `f` on every cell of the range `l..=h`.
#[inline(always)]
fn each_cell((l, h): (glam::IVec3, glam::IVec3), mut f: impl FnMut(glam::IVec3)) {
    for z in l.z..=h.z {
        for y in l.y..=h.y {
            for x in l.x..=h.x {
                f(glam::IVec3::new(x, y, z));
            }
        }
    }
}

/// Whether patches `a` and `b` need the narrow phase: their boxes overlap, and they are
/// not touching neighbours whose normals turn too little to meet.
fn may_touch(pa: &Patch, pb: &Patch) -> bool {
    if pa.hi.cmplt(pb.lo).any() || pb.hi.cmplt(pa.lo).any() {
        return false;
    }
    !(touching(pa, pb) && union_spread(pa, pb) <= CONE_LIMIT)
}

/// Cells of the broad phase's hash grid the patches may cover in all, past which it sweeps
/// instead (a cloth blown up to kilometres).
const HASH_CELLS_MAX: usize = 1 << 22;

/// Patches past which the broad phase hashes rather than sweeps (the sweep is faster for
/// the 169 patches of 50 x 50, the hash for the 4,096 of 256 x 256).
const HASH_PATCHES: usize = 1024;

/// The patch pairs that may touch, sorted: the same pairs either way.
fn broad_phase(scratch: &mut CollisionScratch) {
    if scratch.patches.len() > HASH_PATCHES {
        hashed_pairs(scratch);
    } else {
        swept_pairs(scratch);
    }
}

/// [`broad_phase`] for a few patches: boxes swept and pruned along the widest axis.
fn swept_pairs(scratch: &mut CollisionScratch) {
    let patches = &scratch.patches;
    let (lo, hi) = patches.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), p| (l.min(p.lo), h.max(p.hi)),
    );
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    // The key with the index as tie-break orders patches one way only, whatever the start.
    let before = |a: u32, b: u32| {
        let (ka, kb) = (patches[a as usize].lo[axis], patches[b as usize].lo[axis]);
        ka.total_cmp(&kb).then(a.cmp(&b))
    };
    let order = &mut scratch.order;
    if order.len() != patches.len() || scratch.order_axis != axis {
        order.clear();
        order.extend(0..patches.len() as u32);
        order.sort_by(|&a, &b| before(a, b));
        scratch.order_axis = axis;
    } else {
        // Along the same axis the last sub-step's order is nearly this one's: insertion
        // sort takes a few moves.
        for k in 1..order.len() {
            let mut m = k;
            while m > 0 && before(order[m], order[m - 1]).is_lt() {
                order.swap(m, m - 1);
                m -= 1;
            }
        }
    }
    scratch.pairs.clear();
    for (k, &a) in scratch.order.iter().enumerate() {
        let pa = &patches[a as usize];
        if pa.spread > CONE_LIMIT {
            scratch.pairs.push([a, a]);
        }
        for &b in &scratch.order[k + 1..] {
            let pb = &patches[b as usize];
            if pb.lo[axis] > pa.hi[axis] {
                break;
            }
            if may_touch(pa, pb) {
                scratch.pairs.push([a.min(b), a.max(b)]);
            }
        }
    }
    scratch.pairs.sort_unstable();
}

/// The cells the cell ranges cover in all; a range upside down (a non-finite box) counts as
/// too many.
fn cells_covered(ranges: &[(glam::IVec3, glam::IVec3)]) -> usize {
    ranges.iter().fold(0usize, |sum, (l, h)| {
        let d = h.as_i64vec3() - l.as_i64vec3() + glam::I64Vec3::ONE;
        if d.min_element() < 1 {
            usize::MAX
        } else {
            sum.saturating_add(d.x.saturating_mul(d.y).saturating_mul(d.z) as usize)
        }
    })
}

/// [`broad_phase`] for many patches: their boxes go into a hashed grid of cells their median
/// size, so a patch meets only the few others near it (a flat sheet gives a sweep along any
/// one axis whole rows of overlapping intervals).
fn hashed_pairs(scratch: &mut CollisionScratch) {
    let patches = &scratch.patches;
    let n = patches.len();
    let grid = &mut scratch.grid;
    grid.sizes.clear();
    grid.sizes
        .extend(patches.iter().map(|p| (p.hi - p.lo).max_element()));
    let mid = n / 2;
    let (_, &mut median, _) = grid.sizes.select_nth_unstable_by(mid, f32::total_cmp);
    let size = median.max(1.0e-6);
    let origin = patches
        .iter()
        .fold(Vec3::splat(f32::MAX), |l, p| l.min(p.lo));
    let cell = |v: Vec3| ((v - origin) / size).floor().as_ivec3();
    grid.ranges.clear();
    grid.ranges
        .extend(patches.iter().map(|p| (cell(p.lo), cell(p.hi))));
    let covered = cells_covered(&grid.ranges);
    if covered > HASH_CELLS_MAX {
        swept_pairs(scratch);
        return;
    }
    scratch.pairs.clear();
    // Counting sort of (cell, patch) entries by hashed cell, patches in order.
    let mask = covered.next_power_of_two() - 1;
    let hash = |c: glam::IVec3| {
        ((c.x.wrapping_mul(92_837_111)
            ^ c.y.wrapping_mul(689_287_499)
            ^ c.z.wrapping_mul(283_923_481)) as u32 as usize)
            & mask
    };
    grid.starts.clear();
    grid.starts.resize(mask + 2, 0);
    for &r in &grid.ranges {
        each_cell(r, |c| grid.starts[hash(c) + 1] += 1);
    }
    for k in 1..grid.starts.len() {
        grid.starts[k] += grid.starts[k - 1];
    }
    grid.entries.clear();
    grid.entries.resize(covered, 0);
    grid.fill.clear();
    grid.fill.extend_from_slice(&grid.starts[..mask + 1]);
    for (a, &r) in grid.ranges.iter().enumerate() {
        each_cell(r, |c| {
            let h = hash(c);
            grid.entries[grid.fill[h] as usize] = a as u32;
            grid.fill[h] += 1;
        });
    }
    // Each pair once, in the lowest cell both cover (a cell another hashes onto is skipped).
    let pairs = &mut scratch.pairs;
    for (a, &ra) in grid.ranges.iter().enumerate() {
        let pa = &patches[a];
        if pa.spread > CONE_LIMIT {
            pairs.push([a as u32, a as u32]);
        }
        each_cell(ra, |c| {
            let h = hash(c);
            let bucket = &grid.entries[grid.starts[h] as usize..grid.starts[h + 1] as usize];
            for &b in bucket.iter().filter(|&&b| b as usize > a) {
                let rb = grid.ranges[b as usize];
                if ra.0.max(rb.0) != c || c.cmpgt(rb.1).any() {
                    continue;
                }
                if may_touch(pa, &patches[b as usize]) {
                    pairs.push([a as u32, b]);
                }
            }
        });
    }
    pairs.sort_unstable();
    pairs.dedup();
}

/// The cloth as the narrow phase sees it: the grid's size, the positions now and at the
/// sub-step's start, the held points and the contact's knobs.
struct Layers<'a> {
    nx: usize,
    ny: usize,
    x: &'a mut Points,
    x0: &'a mut Points,
    weights: &'a [f32],
    contact: SelfContact,
}

/// The points of patch `from` against the triangles of patch `to` (indices into the
/// patches).
fn narrow_phase(
    cloth: &mut Layers,
    from: usize,
    to: usize,
    scratch: &mut CollisionScratch,
    counts: &mut CollisionCounts,
) {
    let (nx, ny, weights, contact) = (cloth.nx, cloth.ny, cloth.weights, cloth.contact);
    let (x, x0) = (&mut *cloth.x, &mut *cloth.x0);
    let (patch_from, patch_to) = (scratch.patches[from], scratch.patches[to]);
    let (to_lo, to_hi) = (patch_to.lo, patch_to.hi);
    let grow = Vec3::splat(contact.thickness);
    let paths = &mut scratch.paths;
    // The source's points whose paths meet the target's box, and the box round them grown
    // by the thickness once more: contacts in this call move a point by about that at most.
    let meet = paths
        .patch_lanes(from, &patch_from)
        .points
        .meeting(to_lo, to_hi);
    if meet == 0 {
        return;
    }
    let (hull_lo, hull_hi) = paths.lanes[from].points.union(meet);
    if hull_lo.x > hull_hi.x {
        return;
    }
    let (hull_lo, hull_hi) = (hull_lo - grow, hull_hi + grow);
    // The target's cells as they are now (contacts in this call do not move them here),
    // and those whose swept boxes (grown by the thickness) meet that box.
    let cells = paths.patch_lanes(to, &patch_to).cells;
    let near = cells.meeting(hull_lo, hull_hi);
    if near == 0 {
        return;
    }
    let (i0, j0) = (patch_from.c0.0, patch_from.c0.1);
    let width = owned(patch_from.c0.0, patch_from.c1.0, nx - 1).len();
    let mut todo = meet;
    while todo != 0 {
        let k = todo.trailing_zeros() as usize;
        todo &= todo - 1;
        let (i, j) = (i0 + k % width, j0 + k / width);
        let p = j * nx + i;
        let [plo, phi] = paths.point[p];
        let mut hits = cells.meeting(plo, phi) & near;
        let mut moved_any = false;
        while hits != 0 {
            let c = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let (ci, cj) = (cells.at[c].0 as usize, cells.at[c].1 as usize);
            // Cells with a corner within one point of p are its own neighbourhood
            // (pushing those apart fights the springs and pumps energy in).
            if ci + 2 >= i && ci <= i + 1 && cj + 2 >= j && cj <= j + 1 {
                continue;
            }
            let q = cj * nx + ci;
            for tri in cell_triangles(nx, q) {
                counts.candidates += 1;
                if point_triangle(x, x0, weights, contact, p, tri) {
                    counts.contacts += 1;
                    paths.moved((nx, ny), x, x0, [p, tri[0], tri[1], tri[2]]);
                    moved_any = true;
                }
            }
        }
        if moved_any {
            // The later points are taken where their paths now are.
            let later = u32::MAX.checked_shl(k as u32 + 1).unwrap_or(0);
            todo = paths.lanes[from].points.meeting(to_lo, to_hi) & later;
        }
    }
}

/// The two triangles of the cell with top-left point `q`, as the grid builds them.
pub(super) fn cell_triangles(nx: usize, q: usize) -> [[usize; 3]; 2] {
    [[q, q + nx, q + 1], [q + 1, q + nx, q + nx + 1]]
}

/// Barycentric coordinates of `p`'s projection on the plane of `tri`, and its normal; `None`
/// for a degenerate triangle.
fn project(p: Vec3, [a, b, c]: [Vec3; 3]) -> Option<([f32; 3], Vec3)> {
    let (e0, e1) = (b - a, c - a);
    let n = e0.cross(e1);
    let area2 = n.length_squared();
    if area2 <= 1.0e-20 {
        return None;
    }
    let d = p - a;
    let v = d.cross(e1).dot(n) / area2;
    let w = e0.cross(d).dot(n) / area2;
    Some(([1.0 - v - w, v, w], n / area2.sqrt()))
}

fn inside(bary: [f32; 3]) -> bool {
    bary.iter().all(|&u| u >= -BARY_SLACK)
}

/// Hold point `p` off triangle `tri` by the thickness on the side it started on, with
/// friction. Returns whether anything moved.
fn point_triangle(
    x: &mut Points,
    x0: &mut Points,
    weights: &[f32],
    contact: SelfContact,
    p: usize,
    tri: [usize; 3],
) -> bool {
    let pos = x.get(p);
    let corners = x.get_n(tri);
    let Some((bary, n)) = project(pos, corners) else {
        return false;
    };
    if !inside(bary) {
        return false;
    }
    let bary = clamp_bary(bary);
    let q = corners[0] * bary[0] + corners[1] * bary[1] + corners[2] * bary[2];
    let d1 = (pos - q).dot(n);
    let t = contact.thickness;
    let (start, c0) = (x0.get(p), x0.get_n(tri));
    let (side, d0) = start_side(start, c0, n, d1, t);
    let depth = t - side * d1;
    if depth <= 0.0 {
        return false;
    }
    if side * d1 < 0.0 {
        // On the other side now. A real crossing needs the point to have moved that far
        // against the triangle; a triangle that merely turned over (crumpling cloth) must
        // not fling the point through it.
        let rel = (pos - start) - (q - (c0[0] * bary[0] + c0[1] * bary[1] + c0[2] * bary[2]));
        if d0 - side * d1 > CROSSING_SLACK * rel.length() + t {
            return false;
        }
    }
    let wp = weights[p];
    let wt = tri.map(|k| weights[k]);
    let denom =
        wp + wt[0] * bary[0] * bary[0] + wt[1] * bary[1] * bary[1] + wt[2] * bary[2] * bary[2];
    if denom <= 0.0 {
        return false;
    }
    let normal = n * side;
    let lambda = depth / denom;
    // Overlap already there at the start is taken out of x0 as well: no speed from it.
    let old = (t - d0).clamp(0.0, depth) / depth;
    let shift = |k: usize, delta: Vec3, x: &mut Points, x0: &mut Points| {
        x.set(k, x.get(k) + delta);
        if old > 0.0 {
            x0.set(k, x0.get(k) + delta * old);
        }
    };
    shift(p, normal * (wp * lambda), x, x0);
    for (c, &k) in tri.iter().enumerate() {
        shift(k, -normal * (wt[c] * bary[c] * lambda), x, x0);
    }
    if contact.friction > 0.0 {
        let touch = Touch {
            bary,
            normal,
            depth,
            denom,
        };
        rub(x, x0, weights, p, tri, &touch, contact.friction);
    }
    true
}

fn clamp_bary(b: [f32; 3]) -> [f32; 3] {
    let c = b.map(|u| u.max(0.0));
    let s = c[0] + c[1] + c[2];
    if s > 0.0 {
        c.map(|u| u / s)
    } else {
        [1.0 / 3.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The broad phase's two ways (sweep and hash) on one cloth.
    fn both_ways(nx: usize, ny: usize, at: impl Fn(usize, usize) -> Vec3) -> [Vec<[u32; 2]>; 2] {
        let positions: Vec<Vec3> = (0..nx * ny).map(|p| at(p % nx, p / nx)).collect();
        let mut x = Points::default();
        x.load(&positions);
        let mut scratch = CollisionScratch {
            patches: patches_of(nx, ny),
            ..CollisionScratch::default()
        };
        refit(
            (nx, ny),
            (&x, &x),
            (0.01, 0.0),
            &mut scratch.patches,
            &mut scratch.refit,
        );
        swept_pairs(&mut scratch);
        let swept = scratch.pairs.clone();
        hashed_pairs(&mut scratch);
        [swept, scratch.pairs.clone()]
    }

    #[test]
    fn a_kept_broad_phase_holds_every_pair_while_points_stay_within_its_margin() {
        let (nx, ny, cell, t) = (50, 50, 0.02, 0.01);
        let crumpled = |i: usize, j: usize| {
            let (u, v) = (i as f32 * cell, j as f32 * cell);
            Vec3::new(
                u + 0.03 * (v * 23.0).sin(),
                v + 0.03 * (u * 19.0).cos(),
                0.05 * (u * 31.0).sin() * (v * 17.0).cos(),
            )
        };
        let at: Vec<Vec3> = (0..nx * ny).map(|p| crumpled(p % nx, p / nx)).collect();
        let mut x = Points::default();
        x.load(&at);
        for margin in [REUSE_MARGIN * t, WIDE_REUSE_MARGIN * t] {
            let mut kept = CollisionScratch::default();
            patch_pairs((nx, ny), (&x, &x), (t, margin), &mut kept);
            kept.seen.copy_from(&x);
            kept.seen_grid = (nx, ny);
            let kept_pairs = kept.pairs.clone();
            // Each point moved in its own direction, by 0.99 of the margin at the end and by
            // a little less at the start: a cloth that has crept the most a kept broad phase allows.
            let moved = |reach: f32, seed: f32| {
                let shifted: Vec<Vec3> = at
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| {
                        let a = k as f32 * seed;
                        let dir = Vec3::new(a.sin(), (a * 1.7).cos(), (a * 2.3).sin()).normalize();
                        p + dir * reach
                    })
                    .collect();
                let mut out = Points::default();
                out.load(&shifted);
                out
            };
            let (now, then) = (moved(0.99 * margin, 0.37), moved(0.8 * margin, 0.91));
            assert!(kept.covers((nx, ny), &[&now, &then]));
            let mut fresh = CollisionScratch::default();
            patch_pairs((nx, ny), (&now, &then), (t, 0.0), &mut fresh);
            assert!(fresh.pairs.len() > 20, "only {} pairs", fresh.pairs.len());
            let missed: Vec<_> = fresh
                .pairs
                .iter()
                .filter(|p| kept_pairs.binary_search(p).is_err())
                .collect();
            assert!(missed.is_empty(), "the kept pairs miss {missed:?}");
            // Past the margin the broad phase is made again.
            let far = moved(1.01 * margin, 0.37);
            assert!(!kept.covers((nx, ny), &[&far, &then]));
            assert!(!kept.covers((nx, ny + 1), &[&now, &then]));
        }
    }

    #[test]
    fn a_broad_phase_that_met_nothing_is_kept_over_the_wide_margin_and_one_that_met_something_over_the_usual(
    ) {
        let (nx, ny, cell, t) = (20, 20, 0.02, 0.01);
        let (usual, wide) = (REUSE_MARGIN * t, WIDE_REUSE_MARGIN * t);
        let weights = vec![1.0; nx * ny];
        let contact = SelfContact {
            thickness: t,
            friction: 0.0,
        };
        // One sub-step of self-collision on `at` moved by `shift` along x, at rest.
        let step = |at: &[Vec3], shift: f32, scratch: &mut CollisionScratch| {
            let moved: Vec<Vec3> = at.iter().map(|&p| p + Vec3::X * shift).collect();
            let (mut x, mut x0) = (Points::default(), Points::default());
            x.load(&moved);
            x0.load(&moved);
            resolve_self_collisions((nx, ny), &mut x, &mut x0, &weights, contact, scratch)
        };
        let flat: Vec<Vec3> = (0..nx * ny)
            .map(|p| {
                let (u, v) = ((p % nx) as f32 * cell, (p / nx) as f32 * cell);
                Vec3::new(u, v, 0.01 * (u * 4.0).sin())
            })
            .collect();
        // Folded across the middle row onto itself, 6 mm apart.
        let folded: Vec<Vec3> = (0..nx * ny)
            .map(|p| {
                let (i, j) = (p % nx, p / nx);
                let u = i as f32 * cell;
                match j.checked_sub(ny / 2) {
                    None => Vec3::new(u, j as f32 * cell, 0.0),
                    Some(k) => Vec3::new(u, (ny / 2 - 1 - k) as f32 * cell, 0.006),
                }
            })
            .collect();
        let mut s = CollisionScratch::default();
        let first = step(&flat, 0.0, &mut s);
        assert!(!first.reused && first.patch_pairs == 0);
        assert_eq!(first.broad_phases, 1);
        let held = step(&flat, 0.5 * usual, &mut s);
        assert!(held.reused && held.broad_phases == 0);
        // Past the usual margin it is made again, with the wide one since nothing met.
        let wide_one = step(&flat, 1.5 * usual, &mut s);
        assert!(!wide_one.reused && wide_one.broad_phases == 1);
        assert!(step(&flat, 1.5 * usual + 0.9 * wide, &mut s).reused);
        assert!(!step(&flat, 1.5 * usual + 1.1 * wide, &mut s).reused);
        // Waved so that the wide margin's cones pass the limit but the usual's do not: the
        // wide try meets something, the usual margin nothing, and the next broad phase
        // skips the try.
        let waved: Vec<Vec3> = (0..nx * ny)
            .map(|p| {
                let (u, v) = ((p % nx) as f32 * cell, (p / nx) as f32 * cell);
                Vec3::new(u, v, 0.03 * (u * 20.0).sin())
            })
            .collect();
        let mut s = CollisionScratch::default();
        assert_eq!(step(&flat, 0.0, &mut s).broad_phases, 1);
        let failed = step(&waved, 0.0, &mut s);
        assert!(failed.broad_phases == 2 && failed.patch_pairs == 0);
        assert_eq!(step(&waved, 1.5 * usual, &mut s).broad_phases, 1);
        assert_eq!(step(&waved, 3.0 * usual, &mut s).broad_phases, 2);
        // Failing again in a row, it waits twice as long, then four times.
        let made: Vec<u32> = (0..8)
            .map(|k| step(&waved, (4.5 + 1.5 * k as f32) * usual, &mut s).broad_phases)
            .collect();
        assert_eq!(made, [1, 1, 2, 1, 1, 1, 1, 2]);
        // A cloth that then meets itself is found by the wide try, and gets the broad phase
        // of the usual margin: the pairs one made afresh finds, kept over that margin.
        let mut x = Points::default();
        x.load(&folded);
        let mut fresh = CollisionScratch::default();
        patch_pairs((nx, ny), (&x, &x), (t, usual), &mut fresh);
        assert!(!fresh.pairs.is_empty());
        let met = step(&folded, 0.0, &mut s);
        assert!(!met.reused);
        assert_eq!(met.patch_pairs as usize, fresh.pairs.len());
        assert_eq!(s.pairs, fresh.pairs);
        assert!(step(&folded, 0.5 * usual, &mut s).reused);
        assert!(!step(&folded, 1.5 * usual, &mut s).reused);
    }

    #[test]
    fn hashed_and_swept_broad_phases_find_the_same_pairs() {
        let cell = 0.02;
        // Crumpled: waves in every direction, so many patches turn and meet.
        let crumpled = |i: usize, j: usize| {
            let (u, v) = (i as f32 * cell, j as f32 * cell);
            Vec3::new(
                u + 0.03 * (v * 23.0).sin(),
                v + 0.03 * (u * 19.0).cos(),
                0.05 * (u * 31.0).sin() * (v * 17.0).cos(),
            )
        };
        // Folded flat onto itself along the middle, 5 mm apart.
        let folded = |i: usize, j: usize| {
            let (u, v) = (i as f32 * cell, j as f32 * cell);
            if u < 0.4 {
                Vec3::new(u, v, 0.0)
            } else {
                Vec3::new(0.8 - u, v, 0.005)
            }
        };
        for (name, nx, ny) in [("50", 50, 50), ("81 x 37", 81, 37)] {
            let [swept, hashed] = both_ways(nx, ny, crumpled);
            assert!(
                swept.len() > 20,
                "{name} crumpled: only {} pairs",
                swept.len()
            );
            assert_eq!(swept, hashed, "{name} crumpled");
            let [swept, hashed] = both_ways(nx, ny, folded);
            assert!(!swept.is_empty(), "{name} folded: no pairs");
            assert_eq!(swept, hashed, "{name} folded");
        }
    }

    #[test]
    fn path_boxes_kept_up_to_date_match_boxes_made_anew() {
        let (nx, ny) = (7, 5);
        let at = |k: usize, lift: f32| Vec3::new((k % nx) as f32, (k / nx) as f32, lift);
        let (mut x, mut x0) = (Points::default(), Points::default());
        x.load(&(0..nx * ny).map(|k| at(k, 0.1)).collect::<Vec<_>>());
        x0.load(&(0..nx * ny).map(|k| at(k, 0.0)).collect::<Vec<_>>());
        let patches = patches_of(nx, ny);
        let mut kept = PathBoxes::default();
        kept.fill((nx, ny), &x, &x0, 0.1);
        // Every patch's lanes made before the move but one's, which is made after it.
        let late = 1;
        for (k, patch) in patches.iter().enumerate().filter(|&(k, _)| k != late) {
            kept.patch_lanes(k, patch);
        }
        let before = kept.cell.clone();
        // A contact's four points, a corner and an edge among them, moved in x and x0.
        let points = [0, 9, 10, 34];
        for (m, &k) in points.iter().enumerate() {
            x.set(k, x.get(k) + Vec3::new(0.3, -0.2, 0.5 * m as f32));
            x0.set(k, x0.get(k) - Vec3::splat(0.25));
        }
        kept.moved((nx, ny), &x, &x0, points);
        let mut anew = PathBoxes::default();
        anew.fill((nx, ny), &x, &x0, 0.1);
        assert_eq!(kept.point, anew.point);
        assert_eq!(kept.cell, anew.cell);
        for (k, patch) in patches.iter().enumerate() {
            let fresh = *anew.patch_lanes(k, patch);
            assert_eq!(*kept.patch_lanes(k, patch), fresh, "patch {k}");
        }
        // The moves did change the boxes (so the two agree on new values).
        assert_ne!(kept.cell, before);
    }
}
