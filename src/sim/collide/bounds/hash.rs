//! A hashed uniform grid of boxes, built by a counting sort: what a rebuild queries for the
//! primitives near a point or an edge.

use glam::{IVec3, Vec3};

/// Most cells one box may cover; a bigger box (a blown-up cloth) goes in every query's list.
const MAX_CELLS: i32 = 64;
/// Most cells one query may visit; a bigger query (a blown-up cloth) takes every box.
const MAX_QUERY_CELLS: i32 = 1024;

/// Boxes binned by the grid cells they overlap. Cells wrap into buckets, so a bucket may
/// hold boxes of other cells: queries test each box they get.
#[derive(Debug, Clone, Default)]
pub(crate) struct BoxHash {
    cell: f32,
    /// Bucket `k` holds `items[starts[k] .. starts[k + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
    /// The box of each entry of `items`, beside it: a query tests the boxes it reads in
    /// order, and only the few near ones reach the caller.
    item_boxes: Vec<(Vec3, Vec3)>,
    /// Boxes too big for the grid: every query sees them.
    big: Vec<u32>,
    /// How many boxes were binned.
    len: u32,
}

/// Where the cells' corners sit, in cells: off the grid's own lines, so that a flat flag's
/// rows (which sit a whole number of cells apart) do not each straddle two rows of cells.
const ORIGIN: Vec3 = Vec3::new(0.371, 0.613, 0.229);

fn cell_of(p: Vec3, inv: f32) -> IVec3 {
    // Clamped so that a far-flung (blown-up) point cannot overflow the cell index.
    (p * inv + ORIGIN)
        .floor()
        .clamp(Vec3::splat(-1.0e6), Vec3::splat(1.0e6))
        .as_ivec3()
}

/// Cells wrap round a 64 x 64 x 32 grid of buckets: neighbouring cells stay neighbours in
/// memory, so a sweep of queries along the cloth reads the table in order, and only cells
/// whole wraps apart share a bucket.
const WRAP_BITS: [u32; 3] = [6, 6, 5];
/// Buckets in the wrapped grid.
const BUCKETS: usize = 1 << (WRAP_BITS[0] + WRAP_BITS[1] + WRAP_BITS[2]);

fn bucket(c: IVec3) -> u32 {
    let [bx, by, bz] = WRAP_BITS;
    let (x, y, z) = (c.x as u32, c.y as u32, c.z as u32);
    (x & ((1 << bx) - 1)) | ((y & ((1 << by) - 1)) << bx) | ((z & ((1 << bz) - 1)) << (bx + by))
}

/// Call `f` with the bucket of every cell from `a` to `b`.
fn for_cells(a: IVec3, b: IVec3, mut f: impl FnMut(u32)) {
    for z in a.z..=b.z {
        for y in a.y..=b.y {
            for x in a.x..=b.x {
                f(bucket(IVec3::new(x, y, z)));
            }
        }
    }
}

fn too_big(a: IVec3, b: IVec3) -> bool {
    covers_more(a, b, MAX_CELLS)
}

fn covers_more(a: IVec3, b: IVec3, most: i32) -> bool {
    let n = (b - a + 1).max(IVec3::ONE);
    n.x.saturating_mul(n.y).saturating_mul(n.z) > most
}

impl BoxHash {
    /// Bin `boxes` in cells `cell` wide.
    pub(crate) fn build(&mut self, boxes: &[(Vec3, Vec3)], cell: f32) {
        self.cell = cell;
        self.len = boxes.len() as u32;
        let inv = 1.0 / cell;
        let buckets = BUCKETS;
        self.starts.clear();
        self.starts.resize(buckets + 1, 0);
        self.big.clear();
        for (k, &(lo, hi)) in boxes.iter().enumerate() {
            let (a, b) = (cell_of(lo, inv), cell_of(hi, inv));
            if too_big(a, b) {
                self.big.push(k as u32);
                continue;
            }
            for_cells(a, b, |h| self.starts[h as usize + 1] += 1);
        }
        for k in 0..buckets {
            self.starts[k + 1] += self.starts[k];
        }
        self.items.clear();
        self.items.resize(self.starts[buckets] as usize, 0);
        self.item_boxes.clear();
        self.item_boxes
            .resize(self.starts[buckets] as usize, (Vec3::ZERO, Vec3::ZERO));
        let mut fill = self.starts.clone();
        for (k, &(lo, hi)) in boxes.iter().enumerate() {
            let (a, b) = (cell_of(lo, inv), cell_of(hi, inv));
            if too_big(a, b) {
                continue;
            }
            for_cells(a, b, |h| {
                let at = &mut fill[h as usize];
                self.items[*at as usize] = k as u32;
                self.item_boxes[*at as usize] = (lo, hi);
                *at += 1;
            });
        }
    }

    /// The cells `(lo, hi)` overlaps, as a range of cell coordinates, or `None` when the
    /// box is too big for the grid (every box is then a candidate: [`BoxHash::len`]).
    #[inline]
    pub(crate) fn cells(&self, lo: Vec3, hi: Vec3) -> Option<(IVec3, IVec3)> {
        let inv = 1.0 / self.cell;
        let (a, b) = (cell_of(lo, inv), cell_of(hi, inv));
        (!covers_more(a, b, MAX_QUERY_CELLS)).then_some((a, b))
    }

    /// The boxes binned in the bucket of cell `c` (some of other cells: test them), and
    /// the boxes themselves.
    #[inline(always)]
    pub(crate) fn in_cell(&self, c: IVec3) -> (&[u32], &[(Vec3, Vec3)]) {
        let h = bucket(c) as usize;
        let r = self.starts[h] as usize..self.starts[h + 1] as usize;
        (&self.items[r.clone()], &self.item_boxes[r])
    }

    /// The boxes too big to bin: every query must take them.
    pub(crate) fn big(&self) -> &[u32] {
        &self.big
    }

    /// How many boxes were binned.
    pub(crate) fn len(&self) -> u32 {
        self.len
    }
}

/// Run `body` with `k` for every box binned in a cell that the query box `(lo, hi)`
/// comes within `reach` of (some more than once: the caller
/// drops repeats), and for every box too big to bin. A macro, so that the body is inlined
/// into the loops of the caller; `boxes` holds every box, for the big ones.
macro_rules! for_each_near {
    ($hash:expr, $boxes:expr, $query:expr, $reach:expr, |$k:ident| $body:block) => {{
        let (hash, query, reach): (_, (Vec3, Vec3), f32) = (&$hash, $query, $reach);
        let reach2 = reach * reach;
        for &$k in hash.big() {
            if box_distance2(query, $boxes[$k as usize]) < reach2 {
                $body
            }
        }
        match hash.cells(query.0 - Vec3::splat(reach), query.1 + Vec3::splat(reach)) {
            Some((a, b)) => {
                for z in a.z..=b.z {
                    for y in a.y..=b.y {
                        for x in a.x..=b.x {
                            let (items, boxes) = hash.in_cell(glam::IVec3::new(x, y, z));
                            for (&$k, &bx) in items.iter().zip(boxes) {
                                if box_distance2(query, bx) < reach2 {
                                    $body
                                }
                            }
                        }
                    }
                }
            }
            None => {
                for $k in 0..hash.len() {
                    if box_distance2(query, $boxes[$k as usize]) < reach2 {
                        $body
                    }
                }
            }
        }
    }};
}
pub(crate) use for_each_near;
