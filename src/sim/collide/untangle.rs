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
use crate::sim::kernels::lanes::Points;
use glam::{DVec3, Vec3};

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

/// The impact zones (a union–find over points), their members, and the cells and patches
/// that must be tested again.
#[derive(Debug, Clone, Default)]
struct Zones {
    parent: Vec<u32>,
    member: Vec<bool>,
    /// Members in the order they joined, and where each was when the stage began.
    members: Vec<u32>,
    entry: Vec<Vec3>,
    /// Free members (weight above 0).
    free: Vec<u32>,
    /// Per zone root: summed motion and count of its free members, and of its driven ones.
    free_sum: Vec<Vec3>,
    free_count: Vec<u32>,
    held_sum: Vec<Vec3>,
    held_count: Vec<u32>,
    /// Per zone root: the zone lies against the pole and moves with it.
    pinned: Vec<bool>,
    /// The pole's motion this sub-step.
    pole_shift: Vec3,
    /// Height of the ground, and per zone root the least upward motion that keeps its
    /// members above it.
    ground: f32,
    floor: Vec<f32>,
    /// The driven point that gives way.
    yielding: Option<u32>,
    /// Cells with a corner moved in the last round (all cells in the first).
    dirty: Vec<bool>,
    /// Patches with a dirty cell.
    dirty_patches: Vec<bool>,
}

impl Zones {
    /// Begin a call on `n` points and `cells` cells: no zones, the ground and the yielding
    /// point from `limits`.
    fn begin(&mut self, n: usize, cells: usize, limits: &ZoneLimits) {
        self.reset(n, cells);
        self.ground = limits.ground;
        self.yielding = limits.yielding.filter(|&k| (k as usize) < n);
    }

    /// Take the crossings `found` into zones (each crossing's points joined), move the
    /// zones that grew, and mark every crossing's cells for the next round's test; true
    /// when a zone grew.
    fn take_in(
        &mut self,
        nx: usize,
        ny: usize,
        x: &mut Points,
        start: &Points,
        weights: &[f32],
        found: &[[u32; 5]],
    ) -> bool {
        self.dirty.fill(false);
        self.dirty_patches.fill(false);
        let mut grew = false;
        for group in found {
            for &k in group {
                grew |= self.enter(k, x, weights);
                grew |= self.join(group[0], k);
            }
        }
        // Zones that did not change are where the last round put them, and the nudges
        // since: moving them again would only undo those.
        if grew {
            self.apply(nx, ny, x, start, weights);
        }
        // The crossings found are tested again even where the zones did not move them: a
        // zone moved as its driven point does can leave its free points where they were.
        for group in found {
            for &k in group {
                self.mark(nx, ny, k as usize);
            }
        }
        grew
    }

    /// No zones, every cell to test. Only the last call's members need clearing (the sums
    /// are cleared after each use).
    fn reset(&mut self, n: usize, cells: usize) {
        if self.parent.len() == n {
            for &k in &self.members {
                self.parent[k as usize] = k;
                self.member[k as usize] = false;
                self.pinned[k as usize] = false;
            }
        } else {
            self.parent.clear();
            self.parent.extend(0..n as u32);
            self.member.clear();
            self.member.resize(n, false);
            for v in [&mut self.free_sum, &mut self.held_sum] {
                v.clear();
                v.resize(n, Vec3::ZERO);
            }
            for v in [&mut self.free_count, &mut self.held_count] {
                v.clear();
                v.resize(n, 0);
            }
            self.pinned.clear();
            self.pinned.resize(n, false);
            self.floor.clear();
            self.floor.resize(n, f32::NEG_INFINITY);
        }
        self.members.clear();
        self.entry.clear();
        self.free.clear();
        self.dirty.clear();
        self.dirty.resize(cells, true);
    }

    fn root(&mut self, k: u32) -> u32 {
        let mut r = k;
        while self.parent[r as usize] != r {
            r = self.parent[r as usize];
        }
        // Path compression keeps later finds short.
        let mut k = k;
        while self.parent[k as usize] != r {
            let next = self.parent[k as usize];
            self.parent[k as usize] = r;
            k = next;
        }
        r
    }

    /// Put `k` in a zone (its own, if new). Returns whether it was new.
    fn enter(&mut self, k: u32, x: &Points, weights: &[f32]) -> bool {
        if self.member[k as usize] {
            return false;
        }
        self.member[k as usize] = true;
        self.members.push(k);
        self.entry.push(x.get(k as usize));
        // The yielding point moves, and leaves, with its zone, as a free point does.
        if weights[k as usize] > 0.0 || self.yielding == Some(k) {
            self.free.push(k);
        }
        true
    }

    /// Join the zones of `a` and `b` (the smaller root wins, so the order is fixed). Returns
    /// whether they were apart.
    fn join(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.root(a), self.root(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        self.parent[hi as usize] = lo;
        self.pinned[lo as usize] |= self.pinned[hi as usize];
        true
    }

    /// Move every free member, and the yielding point, to its start shifted by its zone's
    /// motion: the mean of the zone's other driven points if it has any (they cannot give
    /// way), else the mean of its free points, across the pole's axis the pole's own if the
    /// zone lies against it; raised as far as it takes to keep every member above the
    /// ground.
    fn apply(&mut self, nx: usize, ny: usize, x: &mut Points, start: &Points, weights: &[f32]) {
        for m in 0..self.members.len() {
            let k = self.members[m];
            let r = self.root(k) as usize;
            let motion = self.entry[m] - start.get(k as usize);
            self.floor[r] = self.floor[r].max(self.ground - start.get(k as usize).y);
            if weights[k as usize] > 0.0 {
                self.free_sum[r] += motion;
                self.free_count[r] += 1;
            } else if self.yielding != Some(k) {
                self.held_sum[r] += motion;
                self.held_count[r] += 1;
            }
        }
        // The yielding point drives no zone but moves with its own.
        let yields = self.yielding.map(|y| y as usize);
        for m in 0..self.members.len() {
            let k = self.members[m] as usize;
            if weights[k] == 0.0 && yields != Some(k) {
                continue;
            }
            let r = self.root(k as u32) as usize;
            let mut motion = if self.held_count[r] > 0 {
                self.held_sum[r] / self.held_count[r] as f32
            } else if self.free_count[r] == 0 {
                // Only the yielding point: it waits at its start.
                Vec3::ZERO
            } else {
                let mean = self.free_sum[r] / self.free_count[r] as f32;
                if self.pinned[r] {
                    // Along the pole's axis the zone keeps its own motion: sliding down the
                    // pole never takes it into the pole.
                    Vec3::new(self.pole_shift.x, mean.y, self.pole_shift.z)
                } else {
                    mean
                }
            };
            motion.y = motion.y.max(self.floor[r]);
            let to = start.get(k) + motion;
            if to != x.get(k) {
                x.set(k, to);
                self.mark(nx, ny, k);
            }
        }
        for m in 0..self.members.len() {
            let k = self.members[m] as usize;
            self.free_sum[k] = Vec3::ZERO;
            self.held_sum[k] = Vec3::ZERO;
            self.free_count[k] = 0;
            self.held_count[k] = 0;
            self.floor[k] = f32::NEG_INFINITY;
        }
    }

    /// Mark the up to four cells with corner `k`, and their patches, for testing again.
    fn mark(&mut self, nx: usize, ny: usize, k: usize) {
        let across = (nx - 1).div_ceil(PATCH);
        let (i, j) = (k % nx, k / nx);
        for cj in j.saturating_sub(1)..j.min(ny - 2) + 1 {
            for ci in i.saturating_sub(1)..i.min(nx - 2) + 1 {
                self.dirty[cj * (nx - 1) + ci] = true;
                self.dirty_patches[(cj / PATCH) * across + ci / PATCH] = true;
            }
        }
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
    (nx, ny): (usize, usize),
    x: &mut Points,
    start: &Points,
    weights: &[f32],
    limits: &ZoneLimits,
    shared: &CollisionScratch,
    s: &mut UntangleScratch,
) -> UntangleCounts {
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

/// The parts of [`UntangleScratch`] a round's search for new crossings works in: all but
/// the broad phase it searches over.
struct Search<'s> {
    zones: &'s Zones,
    boxed: &'s mut [bool],
    lanes: &'s mut [Cells],
    cell_lo: &'s mut [Vec3],
    cell_hi: &'s mut [Vec3],
    cell_normals: &'s mut [[Vec3; 2]],
    cell_seen: &'s mut [u32],
    call: u32,
    found: &'s mut Vec<[u32; 5]>,
}

impl Search<'_> {
    /// Every new crossing between the cells of the patch pairs where a zone moved (all, the
    /// first round) into `found`: each patch's cell boxes brought up to date when first
    /// needed, then the cells of each that meet the other's box tested in lanes.
    fn find(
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
const NUDGE: f32 = 1.0e-5;

/// Undo crossings that rounding made, where the start lay in the triangle's plane or on its
/// side: an edge end within [`NUDGE`] of the triangle's plane goes to the side its other end
/// is on (or, if it is driven, the triangle's free corners the other way), and an edge
/// within it of a side's line goes across that line to the triangle's outside. The sides
/// come from the end positions alone: a start that lay in the plane has no side to trust.
/// Returns whether any point moved.
fn nudge_off_planes(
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

/// A point's structural and shear springs, as grid offsets.
const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
];

/// Whether segment `ab` passes inside the pole (by more than rounding).
fn through_pole(a: Vec3, b: Vec3, pole: &PoleCapsule) -> bool {
    nearest_to_axis(a, b, pole).is_some_and(|(_, off)| off.length() < pole.radius * 0.999)
}

/// The unit normals of the two triangles of the cell with top-left corner `q`.
fn cell_normals(nx: usize, x: &Points, q: usize) -> [Vec3; 2] {
    cell_triangles(nx, q).map(|tri| {
        let c = x.get_n(tri);
        (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero()
    })
}

/// Whether cells `(ia, ja)` and `(ib, jb)` (column, row) share a corner, and the block of
/// cells round both (the two, or for cells that share only a corner the four round it)
/// turns so little that it cannot meet itself: the broad phase's test for touching patches
/// ([`CONE_LIMIT`]), made on the cells. It spares the crossing tests of neighbouring cells,
/// nine in ten of those a curved patch paired with itself or its neighbour asks for. The
/// block's normals must all lie within the limit of their sum.
fn gently_curved(
    nx: usize,
    x: &Points,
    ((ia, ja), (ib, jb)): ((usize, usize), (usize, usize)),
    call: u32,
    normals: &mut [[Vec3; 2]],
    seen: &mut [u32],
) -> bool {
    let across = nx - 1;
    if ia.abs_diff(ib) > 1 || ja.abs_diff(jb) > 1 {
        return false;
    }
    let block = [(ia, ja), (ib, jb), (ia, jb), (ib, ja)];
    // Cells that share a side give the block's two other entries as themselves again.
    let mut all = [Vec3::ZERO; 8];
    for (k, &(i, j)) in block.iter().enumerate() {
        let c = j * across + i;
        if seen[c] != call {
            normals[c] = cell_normals(nx, x, j * nx + i);
            seen[c] = call;
        }
        [all[2 * k], all[2 * k + 1]] = normals[c];
    }
    // Each normal within the limit of the sum's direction, without a square root: its dot
    // with the sum at least cos(limit) times the sum's length.
    let sum = all.iter().copied().sum::<Vec3>();
    let least = CONE_LIMIT.cos() * CONE_LIMIT.cos() * sum.length_squared();
    sum != Vec3::ZERO
        && all.iter().all(|n| {
            let d = n.dot(sum);
            d > 0.0 && d * d >= least
        })
}

/// The box over the four corners of the cell with top-left corner `q`.
fn cell_box(nx: usize, x: &Points, q: usize) -> (Vec3, Vec3) {
    let c = x.get_n([q, q + 1, q + nx, q + nx + 1]);
    (
        c[0].min(c[1]).min(c[2]).min(c[3]),
        c[0].max(c[1]).max(c[2]).max(c[3]),
    )
}

/// The edges of the cell with top-left corner `q`: top, left, diagonal, right, bottom.
fn cell_edges(nx: usize, q: usize) -> [[usize; 2]; 5] {
    [
        [q, q + 1],
        [q, q + nx],
        [q + 1, q + nx],
        [q + 1, q + nx + 1],
        [q + nx, q + nx + 1],
    ]
}

/// The edges of cell `qa` against the triangles of cell `qb`: pushes the points of each
/// pair that crosses at `x` but not at `start`.
fn new_crossings(
    nx: usize,
    x: &Points,
    start: &Points,
    qa: usize,
    qb: usize,
    found: &mut Vec<[u32; 5]>,
) {
    for tri in cell_triangles(nx, qb) {
        let corners = x.get_n(tri);
        let (lo, hi) = (
            corners[0].min(corners[1]).min(corners[2]),
            corners[0].max(corners[1]).max(corners[2]),
        );
        for [p, q] in cell_edges(nx, qa) {
            if tri.contains(&p) || tri.contains(&q) {
                continue;
            }
            let (a, b) = (x.get(p), x.get(q));
            if a.max(b).cmplt(lo).any() || a.min(b).cmpgt(hi).any() {
                continue;
            }
            if crosses(a, b, corners) && !crosses(start.get(p), start.get(q), start.get_n(tri)) {
                found.push([p, q, tri[0], tri[1], tri[2]].map(|k| k as u32));
            }
        }
    }
}

/// Six times the signed volume of the tetrahedron `abcd`.
fn volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

/// Whether segment `pq` meets triangle `abc` (touching counts, lying in its plane does
/// not): its ends on opposite sides of the plane, and the line through it on the same side
/// of all three of the triangle's edges.
fn crosses(p: Vec3, q: Vec3, tri: [Vec3; 3]) -> bool {
    let (p, q) = (p.as_dvec3(), q.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let (vp, vq) = (volume(a, b, c, p), volume(a, b, c, q));
    if (vp > 0.0 && vq > 0.0) || (vp < 0.0 && vq < 0.0) || (vp == 0.0 && vq == 0.0) {
        return false;
    }
    let sides = [volume(p, q, a, b), volume(p, q, b, c), volume(p, q, c, a)];
    sides.iter().all(|&v| v >= 0.0) || sides.iter().all(|&v| v <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_test_sees_a_segment_through_a_triangle_and_not_beside_it() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let through = (Vec3::new(0.2, 0.2, -1.0), Vec3::new(0.2, 0.2, 1.0));
        let beside = (Vec3::new(0.8, 0.8, -1.0), Vec3::new(0.8, 0.8, 1.0));
        let above = (Vec3::new(0.2, 0.2, 0.5), Vec3::new(0.2, 0.2, 1.0));
        assert!(crosses(through.0, through.1, tri));
        assert!(crosses(through.1, through.0, tri));
        assert!(!crosses(beside.0, beside.1, tri));
        assert!(!crosses(above.0, above.1, tri));
    }

    /// Whether cells `a` and `b` of a 4 x 4 grid laid at `at` count as gently curved.
    fn gentle(at: &[Vec3], a: (usize, usize), b: (usize, usize)) -> bool {
        let mut x = Points::zeros(at.len());
        x.load(at);
        let cells = 9;
        let (mut normals, mut seen) = (vec![[Vec3::ZERO; 2]; cells], vec![0; cells]);
        gently_curved(4, &x, (a, b), 1, &mut normals, &mut seen)
    }

    #[test]
    fn only_neighbouring_cells_whose_block_turns_little_are_spared() {
        let flat: Vec<Vec3> = (0..16)
            .map(|k| Vec3::new((k % 4) as f32, -((k / 4) as f32), 0.0) * 0.1)
            .collect();
        // Flat: cells sharing a side or a corner are spared, cells further apart are not.
        assert!(gentle(&flat, (0, 0), (1, 0)));
        assert!(gentle(&flat, (0, 0), (1, 1)));
        assert!(gentle(&flat, (1, 0), (0, 1)));
        assert!(!gentle(&flat, (0, 0), (2, 0)));
        assert!(!gentle(&flat, (0, 0), (2, 2)));
        // Folded back over itself between columns 1 and 2: the cells across the fold are
        // tested, the cells on one side still spared.
        let mut folded = flat.clone();
        for k in [2, 3, 6, 7, 10, 11, 14, 15] {
            let p = flat[k];
            folded[k] = Vec3::new(0.2 - (p.x - 0.2), p.y, 0.01 * (p.x - 0.1));
        }
        assert!(!gentle(&folded, (1, 0), (2, 0)));
        assert!(gentle(&folded, (0, 0), (1, 0)));
        assert!(gentle(&folded, (0, 0), (0, 1)));
        // A corner pair counts the two cells round their corner: one of them turned over
        // (its corner (2, 0) pulled across to the far side of (1, 1)-(2, 1)) is tested,
        // though the pair itself lies flat.
        let mut pleat = flat.clone();
        pleat[2] = Vec3::new(0.15, -0.15, 0.0);
        assert!(!gentle(&pleat, (0, 0), (1, 1)));
        assert!(gentle(&pleat, (0, 1), (1, 1)));
    }
}
