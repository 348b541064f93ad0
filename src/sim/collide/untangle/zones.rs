//! Impact zones: a union–find over points, each zone moved as one rigid body.
use super::*;

/// The impact zones (a union–find over points), their members, and the cells and patches
/// that must be tested again.
#[derive(Debug, Clone, Default)]
pub(super) struct Zones {
    pub(super) parent: Vec<u32>,
    pub(super) member: Vec<bool>,
    /// Members in the order they joined, and where each was when the stage began.
    pub(super) members: Vec<u32>,
    pub(super) entry: Vec<Vec3>,
    /// Free members (weight above 0).
    pub(super) free: Vec<u32>,
    /// Per zone root: summed motion and count of its free members, and of its driven ones.
    pub(super) free_sum: Vec<Vec3>,
    pub(super) free_count: Vec<u32>,
    pub(super) held_sum: Vec<Vec3>,
    pub(super) held_count: Vec<u32>,
    /// Per zone root: the zone lies against the pole and moves with it.
    pub(super) pinned: Vec<bool>,
    /// The pole's motion this sub-step.
    pub(super) pole_shift: Vec3,
    /// Height of the ground, and per zone root the least upward motion that keeps its
    /// members above it.
    pub(super) ground: f32,
    pub(super) floor: Vec<f32>,
    /// The driven point that gives way.
    pub(super) yielding: Option<u32>,
    /// Cells with a corner moved in the last round (all cells in the first).
    pub(super) dirty: Vec<bool>,
    /// Patches with a dirty cell.
    pub(super) dirty_patches: Vec<bool>,
}

impl Zones {
    /// Begin a call on `n` points and `cells` cells: no zones, the ground and the yielding
    /// point from `limits`.
    pub(super) fn begin(&mut self, n: usize, cells: usize, limits: &ZoneLimits) {
        self.reset(n, cells);
        self.ground = limits.ground;
        self.yielding = limits.yielding.filter(|&k| (k as usize) < n);
    }

    /// Take the crossings `found` into zones (each crossing's points joined), move the
    /// zones that grew, and mark every crossing's cells for the next round's test; true
    /// when a zone grew.
    pub(super) fn take_in(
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
    pub(super) fn reset(&mut self, n: usize, cells: usize) {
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

    pub(super) fn root(&mut self, k: u32) -> u32 {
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
    pub(super) fn enter(&mut self, k: u32, x: &Points, weights: &[f32]) -> bool {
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
    pub(super) fn join(&mut self, a: u32, b: u32) -> bool {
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
    pub(super) fn apply(
        &mut self,
        nx: usize,
        ny: usize,
        x: &mut Points,
        start: &Points,
        weights: &[f32],
    ) {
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
    pub(super) fn mark(&mut self, nx: usize, ny: usize, k: usize) {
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
