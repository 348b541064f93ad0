//! Untangling: self-collision's fail-safe. Contacts hold layers apart, but at a crease
//! folded past flat an edge can still pass through a triangle a few cells away, where the
//! contacts do not look (pushing there fights the springs). This stage finds every pair of
//! an edge and a triangle sharing no point that crosses at the sub-step's end but did not at
//! its start, and joins the pair's points into an impact zone (Provot 1997; Bridson, Fedkiw
//! and Anderson 2002) that moves as one: its sub-step start shifted by its points' mean
//! motion. Zones grow and merge round after round until no new crossing is left. The start
//! had none, and a zone moved rigidly keeps its start's shape, so the cloth ends the
//! sub-step without new crossings; a zone keeps its momentum and loses only its points'
//! motion relative to one another. A zone stays above the ground, and a spring it would
//! stretch past 1 + τc brings its other end in: a zone that forms sub-step after sub-step
//! would otherwise drag the cloth at its border ever further (the wave, wrapped round the
//! solid pole, reached a strain of 1.29 so).
//!
//! The crossing test is written apart from the metric's ([`crate::sim::judge::intersect`]): signed
//! volumes here, a plane hit and a 2D test there, so the metric can still judge this stage.

use super::layers::{
    cell_lane, cell_triangles, patch_pairs, Cells, CollisionScratch, Patch, CONE_LIMIT, PATCH,
};
use super::pole::{nearest_to_axis, PoleCapsule};
use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::Points;
use crate::sim::mesh::cloth::cell_edges;
use glam::{DVec3, Vec3};

mod cells;
mod search;
mod zones;
use cells::*;
use search::*;
use zones::*;

/// Rounds of finding crossings and growing zones before the stage gives up on a sub-step.
pub const MAX_ROUNDS: usize = 16;

/// What the untangling stage did in one sub-step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UntangleCounts {
    /// New crossings found in the first round.
    pub crossings: u32,
    /// Points in impact zones.
    pub zoned: u32,
    /// New crossings left when the stage gave up (driven points forced them, or the rounds
    /// ran out).
    pub left: u32,
}

/// The solid pole as untangling must respect it: a zone must not leave an edge through the
/// pole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoleGuard {
    /// The pole now.
    pub capsule: PoleCapsule,
    /// How far the pole moved this sub-step, m: a zone against the pole moves with it
    /// across its axis.
    pub shift: Vec3,
}

/// What a zone's motion must respect besides the crossings: the ground, the solid pole,
/// the springs that tie the zone to the rest of the cloth, and which driven point may give
/// way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneLimits {
    /// Height of the ground, m: no zone takes a point below it.
    pub ground: f32,
    /// The solid pole, when it is on.
    pub pole: Option<PoleGuard>,
    /// The springs a zone must not stretch; `None` leaves them to the constraint pass.
    pub springs: Option<ZoneSprings>,
    /// A driven point that gives way (a grabbed one): it moves with its zone and drives
    /// none, since a zone dragged by a grab tears from the cloth round it, and a zone that
    /// the pole also holds cannot follow both.
    pub yielding: Option<u32>,
}

impl ZoneLimits {
    /// Crossings only: no ground, no pole, springs left to the constraint pass.
    pub const NONE: ZoneLimits = ZoneLimits {
        ground: f32::NEG_INFINITY,
        pole: None,
        springs: None,
        yielding: None,
    };
}

/// Scratch buffers of the untangling stage; dropping them costs only a rebuild.
#[derive(Debug, Clone, Default)]
pub struct UntangleScratch {
    broad: CollisionScratch,
    /// Each cell's box at the sub-step's end.
    cell_lo: Vec<Vec3>,
    cell_hi: Vec<Vec3>,
    /// Each cell's two triangles' unit normals at the sub-step's end, found when first
    /// asked for: valid where `cell_seen` holds this call's `call`.
    cell_normals: Vec<[Vec3; 2]>,
    cell_seen: Vec<u32>,
    call: u32,
    zones: Zones,
    /// Each patch's cells and their boxes in lanes, in the patch's row order (valid where
    /// `boxed`), so a box meets all of a patch's cells in a few compares.
    lanes: Vec<Cells>,
    /// Patches whose cells' boxes are up to date.
    boxed: Vec<bool>,
    /// This round's new crossings, as the points of edge and triangle.
    found: Vec<[u32; 5]>,
}

impl UntangleScratch {
    /// Size the per-cell and per-patch buffers for `cells` cells in `count` patches, and
    /// begin a call: every patch to be tested, no cell box up to date.
    fn begin(&mut self, cells: usize, count: usize) {
        self.cell_lo.resize(cells, Vec3::ZERO);
        self.cell_hi.resize(cells, Vec3::ZERO);
        self.cell_normals.resize(cells, [Vec3::ZERO; 2]);
        if self.cell_seen.len() != cells || self.call == u32::MAX {
            self.cell_seen.clear();
            self.cell_seen.resize(cells, 0);
            self.call = 0;
        }
        self.call += 1;
        self.boxed.clear();
        self.boxed.resize(count, false);
        self.lanes.resize(count, Cells::default());
        self.zones.dirty_patches.clear();
        self.zones.dirty_patches.resize(count, true);
    }

    /// This round's new crossings into `found`, over the patch pairs of `shared`'s broad
    /// phase, or of this stage's own with `None`.
    fn find_crossings(
        &mut self,
        nx: usize,
        xs: (&Points, &Points),
        shared: Option<&CollisionScratch>,
    ) {
        let (pairs, patches) = shared.unwrap_or(&self.broad).pairs_and_patches();
        self.found.clear();
        let search = Search {
            zones: &self.zones,
            boxed: &mut self.boxed,
            lanes: &mut self.lanes,
            cell_lo: &mut self.cell_lo,
            cell_hi: &mut self.cell_hi,
            cell_normals: &mut self.cell_normals,
            cell_seen: &mut self.cell_seen,
            call: self.call,
            found: &mut self.found,
        };
        search.find(nx, xs, pairs, patches);
    }

    /// A broad phase of this stage's own (the shared one no longer covers the cloth), and
    /// every cell to be tested again.
    fn own_broad_phase(
        &mut self,
        grid: (usize, usize),
        (x, start): (&Points, &Points),
        margin: f32,
    ) {
        patch_pairs(grid, (x, start), (0.0, margin), &mut self.broad);
        self.zones.dirty.fill(true);
        self.zones.dirty_patches.fill(true);
        self.boxed.fill(false);
    }

    /// The boxes (and, when next asked for, the normals) of the cells a zone moved, anew.
    fn rebox_dirty(&mut self, nx: usize, x: &Points) {
        for c in 0..self.cell_lo.len() {
            if self.zones.dirty[c] {
                let (i, j) = (c % (nx - 1), c / (nx - 1));
                (self.cell_lo[c], self.cell_hi[c]) = cell_box(nx, x, j * nx + i);
                self.cell_seen[c] = 0;
                let (p, lane) = cell_lane(nx, (i, j));
                if self.boxed[p] {
                    debug_assert_eq!(self.lanes[p].at[lane], (i as u32, j as u32));
                    self.lanes[p].set(lane, self.cell_lo[c], self.cell_hi[c]);
                }
            }
        }
    }

    /// The free points the last sub-step put in impact zones: their velocity is the zone's.
    pub fn zoned_points(&self) -> &[u32] {
        &self.zones.free
    }

    /// Forget the last sub-step's zones (a sub-step without untangling).
    pub fn clear_zones(&mut self) {
        self.zones.free.clear();
    }
}

/// Move points in impact zones until no pair of edge and triangle crosses at `x` that did
/// not at `start`.
///
/// `start` are the positions at the sub-step's start, untouched by the other stages; points
/// with `weights[i] == 0` are driven: they never move here, and a zone holding one moves
/// as they do. The `limits` keep zones above the ground; with a pole, an edge a zone would
/// leave through it brings its other end into the zone, and with springs, so does a spring
/// the zone would stretch past its limit.
pub fn untangle(
    ctx: &StepContext,
    x: &mut Points,
    start: &Points,
    limits: &ZoneLimits,
    shared: &CollisionScratch,
    s: &mut UntangleScratch,
) -> UntangleCounts {
    let ((nx, ny), weights) = ((ctx.grid.nx, ctx.grid.ny), ctx.weights);
    let mut counts = UntangleCounts::default();
    s.zones.free.clear();
    if nx < 2 || ny < 2 {
        return counts;
    }
    let cells = (nx - 1) * (ny - 1);
    s.zones.begin(nx * ny, cells, limits);
    let pole = limits.pole.as_ref();
    // Self-collision's broad phase serves while no point is further than its margin from
    // where it saw them (its cones are only as good as the normals they saw); else, or once
    // a zone moves a point further than that, a broad phase of this stage's own, and a test
    // of every cell. Only the sub-step's end counts: a crossing is an overlap there (the
    // start only rules out old ones), so a flag that moved far since its start still
    // shares self-collision's.
    let across = (nx - 1).div_ceil(PATCH);
    let count = across * (ny - 1).div_ceil(PATCH);
    // Zones move points after the broad phase, so it allows them the shared one's margin.
    let margin = shared.margin();
    let mut own = !shared.covers((nx, ny), &[x]);
    if own {
        patch_pairs((nx, ny), (x, start), (0.0, margin), &mut s.broad);
    }
    let mut stale = false;
    s.begin(cells, count);
    for round in 0..MAX_ROUNDS {
        if std::mem::take(&mut stale) {
            s.own_broad_phase((nx, ny), (x, start), margin);
            own = true;
        }
        s.find_crossings(nx, (x, start), if own { None } else { Some(shared) });
        let crossings = s.found.len() as u32;
        if round == 0 {
            counts.crossings = crossings;
        }
        if crossings == 0 {
            return counts;
        }
        let mut grew = s.zones.take_in(nx, ny, x, start, weights, &s.found);
        let zones = &mut s.zones;
        if let Some(guard) = pole {
            grew |= guard_pole(nx, ny, x, start, weights, guard, zones);
        }
        if let Some(springs) = limits.springs {
            grew |= hold_springs((nx, ny), x, start, weights, springs, pole, zones);
        }
        s.rebox_dirty(nx, x);
        let zones = &mut s.zones;
        // A zone that moved further than the broad phase allows can leave its patch's box,
        // or bend the cloth at its border past the patch's normal cone (`start` has not moved
        // since it was found covered).
        let broad = if own { &s.broad } else { shared };
        stale |= !broad.covers((nx, ny), &[x]);
        counts.zoned = zones.members.len() as u32;
        // A zone moved as one can still cross where its start only just did not: a point
        // lying in a triangle's plane (cloth pressed flat on the pole), which rounding puts
        // on the wrong side. Such a point is nudged off the plane, to where the edge misses
        // the triangle.
        if !grew {
            grew = nudge_off_planes(nx, ny, x, weights, &s.found, zones);
        }
        if !grew || round + 1 == MAX_ROUNDS {
            counts.left = crossings;
            return counts;
        }
    }
    counts
}

/// Keep the zones' edges out of the pole: an edge from a zone through the pole brings its
/// other end into the zone, and the zone, now against the pole, moves with it (its start
/// lay outside the pole). Returns whether any zone grew.
fn guard_pole(
    nx: usize,
    ny: usize,
    x: &mut Points,
    start: &Points,
    weights: &[f32],
    guard: &PoleGuard,
    zones: &mut Zones,
) -> bool {
    zones.pole_shift = guard.shift;
    let mut grew = false;
    for _ in 0..MAX_ROUNDS {
        let mut changed = false;
        let mut checked = 0;
        while checked < zones.free.len() {
            let k = zones.free[checked];
            checked += 1;
            let (i, j) = ((k as usize % nx) as isize, (k as usize / nx) as isize);
            let a = x.get(k as usize);
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1), (-1, 1), (1, -1)] {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= nx as isize || nj >= ny as isize {
                    continue;
                }
                let m = (nj as usize * nx + ni as usize) as u32;
                if !through_pole(a, x.get(m as usize), &guard.capsule) {
                    continue;
                }
                let entered = zones.enter(m, x, weights);
                let joined = zones.join(k, m);
                let r = zones.root(k) as usize;
                let pinned = !zones.pinned[r];
                zones.pinned[r] = true;
                grew |= entered;
                changed |= entered || joined || pinned;
            }
        }
        if !changed {
            break;
        }
        zones.apply(nx, ny, x, start, weights);
    }
    grew
}

/// The springs a zone must not stretch: structural and shear, at most `stretch` times
/// their rest length, or as long as they were at the sub-step's start if that was longer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneSprings {
    /// The grid's cell, m: the structural springs' rest length.
    pub cell: f32,
    /// The longest a spring may be, as a multiple of its rest length (1 + τc).
    pub stretch: f32,
}

/// Keep a zone from stretching the springs that tie it to the rest of the cloth: a zone
/// moved as one leaves those springs to the constraint pass, which the zone undoes again
/// the next sub-step, so a zone that forms sub-step after sub-step would stretch them
/// without limit. A spring the zone's motion makes longer than its limit brings its other
/// end into the zone. Returns whether any zone grew.
fn hold_springs(
    (nx, ny): (usize, usize),
    x: &mut Points,
    start: &Points,
    weights: &[f32],
    springs: ZoneSprings,
    pole: Option<&PoleGuard>,
    zones: &mut Zones,
) -> bool {
    let diagonal = springs.cell * std::f32::consts::SQRT_2;
    let mut grew = false;
    for _ in 0..MAX_ROUNDS {
        let mut changed = false;
        for checked in 0..zones.free.len() {
            let k = zones.free[checked] as usize;
            let (i, j) = ((k % nx) as isize, (k / nx) as isize);
            let (a, a0) = (x.get(k), start.get(k));
            for (di, dj) in NEIGHBOURS {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= nx as isize || nj >= ny as isize {
                    continue;
                }
                let m = nj as usize * nx + ni as usize;
                if zones.member[m] {
                    continue;
                }
                let rest = if di != 0 && dj != 0 {
                    diagonal
                } else {
                    springs.cell
                };
                let now = a.distance(x.get(m));
                if now > rest * springs.stretch && now > a0.distance(start.get(m)) {
                    zones.enter(m as u32, x, weights);
                    zones.join(k as u32, m as u32);
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
        grew = true;
        zones.apply(nx, ny, x, start, weights);
        if let Some(guard) = pole {
            guard_pole(nx, ny, x, start, weights, guard, zones);
        }
    }
    grew
}

#[cfg(test)]
mod tests;
