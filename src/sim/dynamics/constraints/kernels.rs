//! The spring kernels of Provot's pass: one formula, with a portable copy written as plain
//! loops and a hand-written AVX2 copy (`avx2.rs`), chosen by the one dispatch point,
//! `lanes::simd_level`. Both give the same bits, so every processor gives the same cloth.
//!
//! The square root and division of a direct correction are the pass's bottleneck (both run
//! on the one divider), so a correction uses a reciprocal square root made from the float's
//! bits and refined by one Newton step (about 17 bits, ample for a correction); only the
//! last few row pairs that do not fill a group of [`GROUP`] take the direct formula.

use crate::sim::kernels::lanes::{simd_kernel, Xyz, XyzMut};

/// The limits of one family: `(1 + τc)·l0`, the squared length past which it is corrected,
/// and the squared length past which a sweep reports the spring as past the hold limit.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limit {
    pub target: f32,
    pub trigger2: f32,
    pub hold2: f32,
}

/// What a sweep (or one kernel of it) found: bits [`OVER`] and [`PAST_HOLD`].
pub(super) type Found = u8;
/// Some spring was over its trigger, and was corrected.
pub(super) const OVER: Found = 1;
/// Some spring was past the hold limit (τc) before it was corrected.
pub(super) const PAST_HOLD: Found = 2;

/// The [`Found`] bits of one spring.
#[inline(always)]
pub(super) fn found_bits(over: bool, past_hold: bool) -> Found {
    over as Found | (past_hold as Found) << 1
}

/// Springs per group: one AVX2 register of lanes.
const GROUP: usize = 8;

/// `1/√x` from a guess made of `x`'s bits (Lomont's constant, 0.2 % off) and one Newton step
/// (5e-6 off): plain IEEE arithmetic, so every processor gives the same bits (the hardware
/// estimate `rsqrtps` differs between Intel and AMD).
#[inline(always)]
fn rsqrt(x: f32) -> f32 {
    let y = f32::from_bits(0x5f37_5a86_u32.wrapping_sub(x.to_bits() >> 1));
    y * (1.5 - (0.5 * x) * (y * y))
}

/// The share of a spring `d = b − a` each end moves, with weights `wa`, `wb` (`WEIGHTED`;
/// else half each), 0 unless the spring is over its trigger.
#[inline(always)]
fn correction<const WEIGHTED: bool>(d: [f32; 3], wa: f32, wb: f32, lim: Limit) -> f32 {
    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let mut over = len2 > lim.trigger2;
    let mut share = 0.5;
    if WEIGHTED {
        let wsum = wa + wb;
        over &= wsum > 0.0;
        share = 1.0 / wsum.max(1.0);
    }
    let s = (1.0 - lim.target * rsqrt(len2)) * share;
    if over {
        s
    } else {
        0.0
    }
}

/// Whether a spring `d = b − a` with weights `wa`, `wb` is over its trigger and past its
/// hold limit, as 0 or 1 each, so that a loop counting them vectorises.
#[inline(always)]
fn over_past<const WEIGHTED: bool>(d: [f32; 3], wa: f32, wb: f32, lim: Limit) -> (u32, u32) {
    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let moves = !WEIGHTED || wa + wb > 0.0;
    (
        ((len2 > lim.trigger2) & moves) as u32,
        ((len2 > lim.hold2) & moves) as u32,
    )
}

/// Springs `a[i]–b[i]` between two windows; `wa`, `wb` their ends' weights when `WEIGHTED`.
/// Most windows of a cloth near rest have nothing over: a scan that only compares finds
/// them, and only a window with a spring over is corrected (all of it, with unconditional
/// stores of a zero correction, since masked stores are far slower).
#[inline(always)]
fn project_windows<const WEIGHTED: bool>(
    a: XyzMut<'_>,
    b: XyzMut<'_>,
    wa: &[f32],
    wb: &[f32],
    lim: Limit,
) -> Found {
    let n = a.x.len();
    let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
    let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
    let (wa, wb) = if WEIGHTED {
        (&wa[..n], &wb[..n])
    } else {
        (&[][..], &[][..])
    };
    let weights = |i: usize| if WEIGHTED { (wa[i], wb[i]) } else { (1.0, 1.0) };
    let (mut over, mut past) = (0, 0);
    for i in 0..n {
        let d = [bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]];
        let (ka, kb) = weights(i);
        let (o, p) = over_past::<WEIGHTED>(d, ka, kb, lim);
        over += o;
        past += p;
    }
    if over > 0 {
        for i in 0..n {
            let d = [bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]];
            let (ka, kb) = weights(i);
            let s = correction::<WEIGHTED>(d, ka, kb, lim);
            let c = d.map(|d| d * s);
            if WEIGHTED {
                ax[i] += c[0] * ka;
                ay[i] += c[1] * ka;
                az[i] += c[2] * ka;
                bx[i] -= c[0] * kb;
                by[i] -= c[1] * kb;
                bz[i] -= c[2] * kb;
            } else {
                ax[i] += c[0];
                ay[i] += c[1];
                az[i] += c[2];
                bx[i] -= c[0];
                by[i] -= c[1];
                bz[i] -= c[2];
            }
        }
    }
    found_bits(over > 0, past > 0)
}

/// Whether the hand-written AVX2 copies run.
#[cfg(target_arch = "x86_64")]
#[inline]
fn avx2() -> bool {
    use crate::sim::kernels::lanes::{simd_level, SimdLevel};
    simd_level() >= SimdLevel::Avx2
}

/// Project each spring `a[i]–b[i]` back to `target` where it is longer than the trigger;
/// `wa`, `wb` are the ends' inverse-mass weights (0 = held).
pub(super) fn project_rows(
    a: XyzMut<'_>,
    b: XyzMut<'_>,
    wa: &[f32],
    wb: &[f32],
    lim: Limit,
) -> Found {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor supports AVX2, as `simd_level` read.
        return unsafe { super::avx2::project_weighted(a, b, wa, wb, lim) };
    }
    project_windows::<true>(a, b, wa, wb, lim)
}

/// [`project_rows`] where every end is free: each moves half the excess.
pub(super) fn project_rows_free(a: XyzMut<'_>, b: XyzMut<'_>, lim: Limit) -> Found {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor supports AVX2, as `simd_level` read.
        return unsafe { super::avx2::project_free(a, b, lim) };
    }
    project_windows::<false>(a, b, &[], &[], lim)
}

/// Project the springs `(2m, 2m + 1)` of one row window with weights `w`: as
/// [`project_rows`] over the pairs of whole groups of [`GROUP`], and the last few pairs
/// (fewer than a group, fixed by the row's length) with the direct formula.
pub(super) fn project_pairs(mut row: XyzMut<'_>, w: &[f32], lim: Limit) -> Found {
    let n = row.x.len();
    let whole = n / (2 * GROUP) * (2 * GROUP);
    let groups = row.sub(0..whole);
    #[cfg(target_arch = "x86_64")]
    let found = if avx2() {
        // SAFETY: the processor supports AVX2, as `simd_level` read.
        unsafe { super::avx2::project_pairs(groups, &w[..whole], lim) }
    } else {
        project_pair_groups(groups, &w[..whole], lim)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let found = project_pair_groups(groups, &w[..whole], lim);
    found | project_pairs_direct(row.sub(whole..n), &w[whole..n], lim)
}

/// Move the ends `a`, `b` of a spring `d = b − a` by `d · s`, each by its weight `w`.
#[inline(always)]
fn apply_pair(p: &mut [&mut [f32]; 3], w: &[f32], (a, b): (usize, usize), d: [f32; 3], s: f32) {
    for (axis, p) in p.iter_mut().enumerate() {
        let c = d[axis] * s;
        p[a] += c * w[a];
        p[b] -= c * w[b];
    }
}

/// The pairs of [`project_pairs`] over whole groups, as plain loops (the portable copy).
fn project_pair_groups(row: XyzMut<'_>, w: &[f32], lim: Limit) -> Found {
    let n = row.x.len();
    let mut p = [row.x, row.y, row.z].map(|p| &mut p[..n]);
    let w = &w[..n];
    let (mut over, mut past) = (0, 0);
    for m in 0..n / 2 {
        let (a, b) = (2 * m, 2 * m + 1);
        let d = [0, 1, 2].map(|axis| p[axis][b] - p[axis][a]);
        let (o, q) = over_past::<true>(d, w[a], w[b], lim);
        over += o;
        past += q;
    }
    if over > 0 {
        for m in 0..n / 2 {
            let (a, b) = (2 * m, 2 * m + 1);
            let d = [0, 1, 2].map(|axis| p[axis][b] - p[axis][a]);
            let s = correction::<true>(d, w[a], w[b], lim);
            apply_pair(&mut p, w, (a, b), d, s);
        }
    }
    found_bits(over > 0, past > 0)
}

/// The last pairs of [`project_pairs`], fewer than a group, with the direct formula.
fn project_pairs_direct(row: XyzMut<'_>, w: &[f32], lim: Limit) -> Found {
    let n = row.x.len();
    let mut p = [row.x, row.y, row.z].map(|p| &mut p[..n]);
    let mut found = 0;
    for m in 0..n / 2 {
        let (a, b) = (2 * m, 2 * m + 1);
        let d = [0, 1, 2].map(|axis| p[axis][b] - p[axis][a]);
        let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let wsum = w[a] + w[b];
        found |= found_bits(false, len2 > lim.hold2 && wsum > 0.0);
        if len2 > lim.trigger2 && wsum > 0.0 {
            found |= OVER;
            let len = len2.sqrt();
            apply_pair(&mut p, w, (a, b), d, (len - lim.target) / (len * wsum));
        }
    }
    found
}

simd_kernel! {
    /// Whether any spring `a[i]–b[i]` with a free end is longer than the trigger.
    pub(super) fn any_over(a: Xyz<'_>, b: Xyz<'_>, wa: &[f32], wb: &[f32], trigger2: f32) -> bool {
        let n = a.x.len();
        let (ax, ay, az) = (&a.x[..n], &a.y[..n], &a.z[..n]);
        let (bx, by, bz) = (&b.x[..n], &b.y[..n], &b.z[..n]);
        let (wa, wb) = (&wa[..n], &wb[..n]);
        let mut found = false;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            found |= len2 > trigger2 && wa[i] + wb[i] > 0.0;
        }
        found
    }
}

/// `to[i · rows + j] = from[j · cols + i]`: one coordinate (or the weights) of a band,
/// column by column; eight by eight in AVX2 registers where the processor has them.
pub fn transpose_plane(from: &[f32], to: &mut [f32], rows: usize, cols: usize) {
    assert!(from.len() >= rows * cols && to.len() >= rows * cols);
    let mut done = (0, 0);
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor supports AVX2, as `simd_level` read; both slices hold
        // `rows · cols`.
        done = unsafe { super::avx2::transpose_tiles(from, to, rows, cols) };
    }
    let (tile_rows, tile_cols) = done;
    for j in 0..rows {
        // Tiled rows are done up to `tile_cols`.
        let first = if j < tile_rows { tile_cols } else { 0 };
        for i in first..cols {
            to[i * rows + j] = from[j * cols + i];
        }
    }
}

simd_kernel! {
    /// Pull each free point of a row with a tether back within `stretch · rest` of `anchor`.
    /// Returns how many moved.
    pub(super) fn tether_row(x: XyzMut<'_>, anchor: [f32; 3], rest: &[f32], w: &[f32], stretch: f32) -> u32 {
        let n = x.x.len();
        let (rest, w) = (&rest[..n], &w[..n]);
        let (px, py, pz) = (&mut x.x[..n], &mut x.y[..n], &mut x.z[..n]);
        let [ax, ay, az] = anchor;
        let mut moved = 0u32;
        for i in 0..n {
            let (dx, dy, dz) = (px[i] - ax, py[i] - ay, pz[i] - az);
            let limit = stretch * rest[i];
            let len2 = dx * dx + dy * dy + dz * dz;
            let s = limit / len2.sqrt();
            let go = w[i] != 0.0 && rest[i] >= 0.0 && len2 > limit * limit;
            px[i] = if go { ax + dx * s } else { px[i] };
            py[i] = if go { ay + dy * s } else { py[i] };
            pz[i] = if go { az + dz * s } else { pz[i] };
            moved += go as u32;
        }
        moved
    }
}

simd_kernel! {
    /// Shorten each span `a[i]–b[i]` longer than `cap[i]` to it, moving its ends by their
    /// weights `wa`, `wb` (a span with both ends held stays). The spans share no point, so
    /// the loop vectorises. Returns how many were shortened.
    pub(super) fn shorten_spans(a: XyzMut<'_>, b: XyzMut<'_>, wa: &[f32], wb: &[f32], cap: &[f32]) -> u32 {
        let n = cap.len();
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        let (wa, wb) = (&wa[..n], &wb[..n]);
        let mut shortened = 0u32;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let total = wa[i] + wb[i];
            let go = len2 > cap[i] * cap[i] && total > 0.0;
            let len = len2.sqrt();
            let s = if go { (len - cap[i]) / (len * total) } else { 0.0 };
            let (sa, sb) = (s * wa[i], s * wb[i]);
            ax[i] += dx * sa;
            ay[i] += dy * sa;
            az[i] += dz * sa;
            bx[i] -= dx * sb;
            by[i] -= dy * sb;
            bz[i] -= dz * sb;
            shortened += go as u32;
        }
        shortened
    }
}
