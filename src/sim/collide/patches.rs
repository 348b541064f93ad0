//! The broad phase: the grid cut into square patches of [`PATCH`] cells, each with the box
//! round its points and the cone of its triangles' normals. Two patches may touch only if
//! their boxes meet; a patch with itself or its neighbour only if their normals turn through
//! more than [`CONE_LIMIT`], since a gently curved piece of cloth cannot meet itself.

use crate::sim::lanes::Points;
use glam::Vec3;

/// Cells along each side of a patch.
pub const PATCH: usize = 4;

/// Most two normals of a patch (or of two neighbours together) may turn from one another,
/// radians, for it to be taken as unable to meet itself.
pub const CONE_LIMIT: f32 = 1.0;

/// One patch: its cells, its box and its normal cone.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Patch {
    /// First cell (column, row) and one past the last.
    pub c0: (usize, usize),
    pub c1: (usize, usize),
    pub lo: Vec3,
    pub hi: Vec3,
    /// Mean normal (unit, or zero for a crumpled patch) and the largest angle any of its
    /// triangles' normals makes with it.
    pub axis: Vec3,
    pub spread: f32,
}

/// The patches of a grid and the pairs of them that may meet.
#[derive(Debug, Clone, Default)]
pub(super) struct Patches {
    pub dims: (usize, usize),
    pub list: Vec<Patch>,
    /// Patches across.
    pub across: usize,
    /// Candidate pairs `[a, b]` with `a <= b`.
    pub pairs: Vec<[u32; 2]>,
    /// The positions the patches were last fitted to: fitting again to the same is free.
    fitted: Points,
    /// Each cell's box (cell `j * (nx - 1) + i`).
    pub cell_lo: Vec<Vec3>,
    pub cell_hi: Vec<Vec3>,
    order: Vec<u32>,
}

impl Patches {
    /// The cells of patch `p` whose boxes meet the box `lo..hi` grown by `grow`, as
    /// `(column, row, cell index)`, into `out`.
    pub fn cells_meeting(
        &self,
        p: &Patch,
        (lo, hi): (Vec3, Vec3),
        grow: f32,
        out: &mut Vec<(usize, usize, usize)>,
    ) {
        out.clear();
        let nx = self.dims.0;
        for j in p.c0.1..p.c1.1 {
            for i in p.c0.0..p.c1.0 {
                let k = j * (nx - 1) + i;
                if (self.cell_lo[k] - grow).cmple(hi).all() && (self.cell_hi[k] + grow).cmpge(lo).all() {
                    out.push((i, j, k));
                }
            }
        }
    }

    /// Fit every patch to the positions `x` of an `nx` x `ny` grid.
    pub fn refit(&mut self, (nx, ny): (usize, usize), x: &Points) {
        if self.dims != (nx, ny) {
            self.dims = (nx, ny);
            self.across = (nx - 1).div_ceil(PATCH);
            let down = (ny - 1).div_ceil(PATCH);
            self.list.clear();
            for pj in 0..down {
                for pi in 0..self.across {
                    let c0 = (pi * PATCH, pj * PATCH);
                    let c1 = ((c0.0 + PATCH).min(nx - 1), (c0.1 + PATCH).min(ny - 1));
                    self.list.push(Patch {
                        c0,
                        c1,
                        ..Patch::default()
                    });
                }
            }
        }
        if self.fitted == *x {
            return;
        }
        self.fitted.copy_from(x);
        let cells = (nx - 1) * (ny - 1);
        self.cell_lo.resize(cells, Vec3::ZERO);
        self.cell_hi.resize(cells, Vec3::ZERO);
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let q = j * nx + i;
                let [a, b, c, d] = x.get_n([q, q + 1, q + nx, q + nx + 1]);
                let k = j * (nx - 1) + i;
                self.cell_lo[k] = a.min(b).min(c).min(d);
                self.cell_hi[k] = a.max(b).max(c).max(d);
            }
        }
        for p in &mut self.list {
            let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
            for j in p.c0.1..p.c1.1 {
                for i in p.c0.0..p.c1.0 {
                    let k = j * (nx - 1) + i;
                    lo = lo.min(self.cell_lo[k]);
                    hi = hi.max(self.cell_hi[k]);
                }
            }
            let mut normals = [Vec3::ZERO; 2 * PATCH * PATCH];
            let mut count = 0;
            let mut sum = Vec3::ZERO;
            for j in p.c0.1..p.c1.1 {
                for i in p.c0.0..p.c1.0 {
                    for t in cell_triangles(nx, j * nx + i) {
                        let [a, b, c] = x.get_n(t);
                        let n = (b - a).cross(c - a).normalize_or_zero();
                        normals[count] = n;
                        count += 1;
                        sum += n;
                    }
                }
            }
            let axis = sum.normalize_or_zero();
            let least = normals[..count]
                .iter()
                .fold(1.0f32, |m, n| m.min(n.dot(axis)));
            p.lo = lo;
            p.hi = hi;
            p.axis = axis;
            p.spread = if axis == Vec3::ZERO {
                std::f32::consts::PI
            } else {
                least.clamp(-1.0, 1.0).acos()
            };
        }
    }

    /// The pairs of patches whose boxes, grown by `grow`, meet and that may touch, in a
    /// fixed order (sweep along x of the box minima).
    pub fn find_pairs(&mut self, grow: f32) {
        self.pairs.clear();
        let list = &self.list;
        self.order.clear();
        self.order.extend(0..list.len() as u32);
        self.order
            .sort_unstable_by(|&a, &b| list[a as usize].lo.x.total_cmp(&list[b as usize].lo.x).then(a.cmp(&b)));
        for (k, &a) in self.order.iter().enumerate() {
            let pa = &list[a as usize];
            if 2.0 * pa.spread > CONE_LIMIT {
                self.pairs.push([a, a]);
            }
            for &b in &self.order[k + 1..] {
                let pb = &list[b as usize];
                if pb.lo.x > pa.hi.x + 2.0 * grow {
                    break;
                }
                let apart = (pa.lo - grow).cmpgt(pb.hi + grow).any()
                    || (pb.lo - grow).cmpgt(pa.hi + grow).any();
                if apart {
                    continue;
                }
                if neighbours(pa, pb) && !turns(pa, pb) {
                    continue;
                }
                self.pairs.push([a.min(b), a.max(b)]);
            }
        }
        self.pairs.sort_unstable();
    }
}

/// The two triangles of the cell whose first corner is point `q`, as point indices.
pub(super) fn cell_triangles(nx: usize, q: usize) -> [[usize; 3]; 2] {
    [[q, q + nx, q + 1], [q + 1, q + nx, q + nx + 1]]
}

/// Patches that share a point (side or corner).
fn neighbours(a: &Patch, b: &Patch) -> bool {
    a.c0.0 <= b.c1.0 && b.c0.0 <= a.c1.0 && a.c0.1 <= b.c1.1 && b.c0.1 <= a.c1.1
}

/// Whether two neighbours' normals together turn past [`CONE_LIMIT`].
fn turns(a: &Patch, b: &Patch) -> bool {
    if a.axis == Vec3::ZERO || b.axis == Vec3::ZERO {
        return true;
    }
    let between = a.axis.dot(b.axis).clamp(-1.0, 1.0).acos();
    between + a.spread + b.spread > CONE_LIMIT
}
