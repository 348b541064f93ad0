//! The broad phase: patch pairs whose swept boxes meet and whose normals turn enough to
//! touch, by sweep and prune or by a hash grid.
use super::*;

/// Whether patches `a` and `b` are the same or touch (share cells' corners or neighbours).
pub(super) fn touching(a: &Patch, b: &Patch) -> bool {
    a.c0.0 <= b.c1.0 + 1 && b.c0.0 <= a.c1.0 + 1 && a.c0.1 <= b.c1.1 + 1 && b.c0.1 <= a.c1.1 + 1
}

/// Half-angle of a cone holding the cones of `a` and `b`.
pub(super) fn union_spread(a: &Patch, b: &Patch) -> f32 {
    let between = fast_acos(a.axis.dot(b.axis));
    a.spread
        .max(b.spread)
        .max((between + a.spread + b.spread) * 0.5)
}

/// Call `f` on every cell of the range `l..=h`.
#[inline(always)]
pub(super) fn each_cell((l, h): (glam::IVec3, glam::IVec3), mut f: impl FnMut(glam::IVec3)) {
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
pub(super) fn may_touch(pa: &Patch, pb: &Patch) -> bool {
    if pa.hi.cmplt(pb.lo).any() || pb.hi.cmplt(pa.lo).any() {
        return false;
    }
    !(touching(pa, pb) && union_spread(pa, pb) <= CONE_LIMIT)
}

/// Cells of the broad phase's hash grid the patches may cover in all, past which it sweeps
/// instead (a cloth blown up to kilometres).
pub(super) const HASH_CELLS_MAX: usize = 1 << 22;

/// Patches past which the broad phase hashes rather than sweeps (the sweep is faster for
/// the 169 patches of 50 x 50, the hash for the 4,096 of 256 x 256).
pub(super) const HASH_PATCHES: usize = 1024;

/// The patch pairs that may touch, sorted: the same pairs either way.
pub(super) fn broad_phase(scratch: &mut CollisionScratch) {
    if scratch.patches.len() > HASH_PATCHES {
        hashed_pairs(scratch);
    } else {
        swept_pairs(scratch);
    }
}

/// [`broad_phase`] for a few patches: boxes swept and pruned along the widest axis.
pub(super) fn swept_pairs(scratch: &mut CollisionScratch) {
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
pub(super) fn cells_covered(ranges: &[(glam::IVec3, glam::IVec3)]) -> usize {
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
pub(super) fn hashed_pairs(scratch: &mut CollisionScratch) {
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
