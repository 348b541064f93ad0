//! The path boxes of points and cells, kept as lanes per patch, and the grid cut into patches.
use super::*;

/// The boxes each point's and each cell's corners' paths span this sub-step (from `x0` to
/// `x`), kept up to date as contacts move points: the narrow phase meets a patch pair's
/// points and cells against them, hundreds of times a sub-step for a folded flag, where
/// reading the corners anew each time was most of its cost. A patch's boxes are also kept
/// as lanes, once a pair first asks for them, so a pair's points and cells meet a box in a
/// few vector compares rather than a loop over each.
#[derive(Debug, Clone, Default)]
pub(super) struct PathBoxes {
    /// Per point: least and greatest corner of its path's box.
    pub(super) point: Vec<[Vec3; 2]>,
    /// Per cell: the box over its four corners' paths.
    pub(super) cell: Vec<[Vec3; 2]>,
    /// Per patch: its owned points' boxes and its cells' boxes grown by `grow`, as lanes;
    /// current where `built` holds this call's stamp.
    pub(super) lanes: Vec<PatchLanes>,
    pub(super) built: Vec<u32>,
    pub(super) call: u32,
    /// How far cell boxes are grown in the lanes (the thickness), m.
    pub(super) grow: f32,
    pub(super) grid: (usize, usize),
}

/// One patch's boxes as lanes: the points it owns ([`owned`], row by row) and its cells
/// grown by the thickness (row by row, as [`patches_of`] cuts them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct PatchLanes {
    pub(super) points: PointLanes,
    pub(super) cells: Cells,
}

/// Lanes of [`PointLanes`]: the most points a patch owns (its cells' corners where it ends
/// the grid), rounded up to whole vectors, and no more than a `u32` has bits.
pub(super) const POINT_LANES: usize = 32;
const _: () = assert!((PATCH + 1) * (PATCH + 1) <= POINT_LANES);

/// A patch's points' path boxes, one lane each; unused lanes hold empty boxes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PointLanes {
    pub(super) lo: [[f32; POINT_LANES]; 3],
    pub(super) hi: [[f32; POINT_LANES]; 3],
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
    pub(super) fn set(&mut self, c: usize, [lo, hi]: [Vec3; 2]) {
        for a in 0..3 {
            (self.lo[a][c], self.hi[a][c]) = (lo[a], hi[a]);
        }
    }

    /// Which lanes' boxes are not apart from the box `[lo, hi]`, as bits.
    #[inline(always)]
    pub(super) fn meeting(&self, lo: Vec3, hi: Vec3) -> u32 {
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
    pub(super) fn union(&self, mask: u32) -> (Vec3, Vec3) {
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
    pub(super) fn fill(&mut self, (nx, ny): (usize, usize), x: &Points, x0: &Points, grow: f32) {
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
    pub(super) fn patch_lanes(&mut self, k: usize, patch: &Patch) -> &PatchLanes {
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
    pub(super) fn point_lane(&self, (i, j): (usize, usize)) -> (usize, usize) {
        let (nx, ny) = self.grid;
        let (cx, cy) = (nx - 1, ny - 1);
        let (cols, rows) = (cx.div_ceil(PATCH), cy.div_ceil(PATCH));
        let (pi, pj) = ((i / PATCH).min(cols - 1), (j / PATCH).min(rows - 1));
        let width = owned(pi * PATCH, ((pi + 1) * PATCH).min(cx), cx).len();
        (pj * cols + pi, (j - pj * PATCH) * width + (i - pi * PATCH))
    }

    /// The box over the paths of the corners of the cell with top-left point `q`.
    #[inline(always)]
    pub(super) fn cell_of(&self, nx: usize, q: usize) -> [Vec3; 2] {
        let c = [q, q + 1, q + nx, q + nx + 1].map(|k| self.point[k]);
        [
            c[0][0].min(c[1][0]).min(c[2][0]).min(c[3][0]),
            c[0][1].max(c[1][1]).max(c[2][1]).max(c[3][1]),
        ]
    }

    /// The boxes again after a contact moved `points`: theirs and their cells', and the
    /// lanes made this call that hold them.
    pub(super) fn moved(
        &mut self,
        (nx, ny): (usize, usize),
        x: &Points,
        x0: &Points,
        points: [usize; 4],
    ) {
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

pub(super) fn patches_of(nx: usize, ny: usize) -> Vec<Patch> {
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
pub(super) fn owned(c0: usize, c1: usize, cells: usize) -> std::ops::Range<usize> {
    c0..if c1 == cells { c1 + 1 } else { c1 }
}
