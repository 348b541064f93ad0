//! Hand-written AVX2 copies of the pass's kernels in [`super::kernels`]: the same formula
//! and the same bits (`tests/portable.rs` holds them to it), with the reciprocal square root
//! eight lanes at a time, the stores of any eight springs none of which is over skipped, and
//! sixteen points of a row split into eight springs' ends with shuffles. The portable loops
//! compiled for AVX2 took about twice as long.

use super::kernels::{Found, Limit};
use crate::sim::kernels::lanes::XyzMut;
use std::arch::x86_64::*;

/// The whole eight-by-eight tiles of [`super::kernels::transpose_plane`]; returns the rows and
/// columns they cover (multiples of eight), for the caller to finish the edges.
#[target_feature(enable = "avx2")]
pub unsafe fn transpose_tiles(
    from: &[f32],
    to: &mut [f32],
    rows: usize,
    cols: usize,
) -> (usize, usize) {
    let (r8, c8) = (rows / 8 * 8, cols / 8 * 8);
    let (src, dst) = (from.as_ptr(), to.as_mut_ptr());
    for j0 in (0..r8).step_by(8) {
        for i0 in (0..c8).step_by(8) {
            let s = src.add(j0 * cols + i0);
            let r: [__m256; 8] = std::array::from_fn(|k| _mm256_loadu_ps(s.add(k * cols)));
            let t0 = _mm256_unpacklo_ps(r[0], r[1]);
            let t1 = _mm256_unpackhi_ps(r[0], r[1]);
            let t2 = _mm256_unpacklo_ps(r[2], r[3]);
            let t3 = _mm256_unpackhi_ps(r[2], r[3]);
            let t4 = _mm256_unpacklo_ps(r[4], r[5]);
            let t5 = _mm256_unpackhi_ps(r[4], r[5]);
            let t6 = _mm256_unpacklo_ps(r[6], r[7]);
            let t7 = _mm256_unpackhi_ps(r[6], r[7]);
            // Columns k and k + 4 of rows 0..4 (u0..u3) and of rows 4..8 (u4..u7).
            let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
            let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
            let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
            let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
            let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
            let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
            let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
            let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
            let out = [
                _mm256_permute2f128_ps::<0x20>(u0, u4),
                _mm256_permute2f128_ps::<0x20>(u1, u5),
                _mm256_permute2f128_ps::<0x20>(u2, u6),
                _mm256_permute2f128_ps::<0x20>(u3, u7),
                _mm256_permute2f128_ps::<0x31>(u0, u4),
                _mm256_permute2f128_ps::<0x31>(u1, u5),
                _mm256_permute2f128_ps::<0x31>(u2, u6),
                _mm256_permute2f128_ps::<0x31>(u3, u7),
            ];
            for (k, v) in out.into_iter().enumerate() {
                _mm256_storeu_ps(dst.add((i0 + k) * rows + j0), v);
            }
        }
    }
    (r8, c8)
}

/// `1/√x` from a guess made of `x`'s bits (Lomont's constant, 0.2 % off) and one Newton
/// step (5e-6 off, ample for a correction): plain IEEE arithmetic, so every x86
/// processor gives the same bits. (The hardware estimate `rsqrtps` differs between
/// Intel and AMD, and so did the cloth.)
#[inline(always)]
unsafe fn rsqrt(x: __m256) -> __m256 {
    let bits = _mm256_castps_si256(x);
    let guess = _mm256_sub_epi32(_mm256_set1_epi32(0x5f37_5a86), _mm256_srli_epi32::<1>(bits));
    let y = _mm256_castsi256_ps(guess);
    let half_x = _mm256_mul_ps(_mm256_set1_ps(0.5), x);
    let t = _mm256_sub_ps(
        _mm256_set1_ps(1.5),
        _mm256_mul_ps(half_x, _mm256_mul_ps(y, y)),
    );
    _mm256_mul_ps(y, t)
}

#[inline(always)]
unsafe fn length2(dx: __m256, dy: __m256, dz: __m256) -> __m256 {
    _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
        _mm256_mul_ps(dz, dz),
    )
}

/// Lanes `0..count` set: the mask of a partial last vector.
#[inline(always)]
unsafe fn first_lanes(count: usize) -> __m256i {
    let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    _mm256_cmpgt_epi32(_mm256_set1_epi32(count as i32), lanes)
}

/// Eight lanes of positions or weights at `p`, only the `mask` lanes read (the rest 0).
#[inline(always)]
unsafe fn load(p: *const f32, mask: Option<__m256i>) -> __m256 {
    match mask {
        None => _mm256_loadu_ps(p),
        Some(m) => _mm256_maskload_ps(p, m),
    }
}

#[inline(always)]
unsafe fn store(p: *mut f32, v: __m256, mask: Option<__m256i>) {
    match mask {
        None => _mm256_storeu_ps(p, v),
        Some(m) => _mm256_maskstore_ps(p, m, v),
    }
}

/// The eight springs at `i` (only the `mask` lanes when given): with weights (`wa`,
/// `wb` non-null), each end moves by its weight over their sum; without, half each.
/// Returns the over-limit lanes as bits.
#[inline(always)]
unsafe fn lane8<const WEIGHTED: bool>(
    a: [*mut f32; 3],
    b: [*mut f32; 3],
    [wa, wb]: [*const f32; 2],
    i: usize,
    mask: Option<__m256i>,
    [trigger2, target, hold2]: [__m256; 3],
) -> i32 {
    let one = _mm256_set1_ps(1.0);
    let [ax, ay, az] = a.map(|p| p.add(i));
    let [bx, by, bz] = b.map(|p| p.add(i));
    let (pax, pay, paz) = (load(ax, mask), load(ay, mask), load(az, mask));
    let (pbx, pby, pbz) = (load(bx, mask), load(by, mask), load(bz, mask));
    let (dx, dy, dz) = (
        _mm256_sub_ps(pbx, pax),
        _mm256_sub_ps(pby, pay),
        _mm256_sub_ps(pbz, paz),
    );
    let len2 = length2(dx, dy, dz);
    let mut over = _mm256_cmp_ps::<_CMP_GT_OQ>(len2, trigger2);
    let mut past = _mm256_cmp_ps::<_CMP_GT_OQ>(len2, hold2);
    let (mut ka, mut kb, mut share) = (one, one, _mm256_set1_ps(0.5));
    if WEIGHTED {
        ka = load(wa.add(i), mask);
        kb = load(wb.add(i), mask);
        let wsum = _mm256_add_ps(ka, kb);
        let moves = _mm256_cmp_ps::<_CMP_GT_OQ>(wsum, _mm256_setzero_ps());
        over = _mm256_and_ps(over, moves);
        past = _mm256_and_ps(past, moves);
        share = _mm256_div_ps(one, _mm256_max_ps(wsum, one));
    }
    let bits = _mm256_movemask_ps(over);
    let past_bits = _mm256_movemask_ps(past);
    if bits != 0 {
        let inv = rsqrt(len2);
        let s = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_mul_ps(target, inv)), share);
        let s = _mm256_and_ps(s, over);
        let (cx, cy, cz) = (
            _mm256_mul_ps(dx, s),
            _mm256_mul_ps(dy, s),
            _mm256_mul_ps(dz, s),
        );
        if WEIGHTED {
            store(ax, _mm256_add_ps(pax, _mm256_mul_ps(cx, ka)), mask);
            store(ay, _mm256_add_ps(pay, _mm256_mul_ps(cy, ka)), mask);
            store(az, _mm256_add_ps(paz, _mm256_mul_ps(cz, ka)), mask);
            store(bx, _mm256_sub_ps(pbx, _mm256_mul_ps(cx, kb)), mask);
            store(by, _mm256_sub_ps(pby, _mm256_mul_ps(cy, kb)), mask);
            store(bz, _mm256_sub_ps(pbz, _mm256_mul_ps(cz, kb)), mask);
        } else {
            store(ax, _mm256_add_ps(pax, cx), mask);
            store(ay, _mm256_add_ps(pay, cy), mask);
            store(az, _mm256_add_ps(paz, cz), mask);
            store(bx, _mm256_sub_ps(pbx, cx), mask);
            store(by, _mm256_sub_ps(pby, cy), mask);
            store(bz, _mm256_sub_ps(pbz, cz), mask);
        }
    }
    bits | past_bits << 8
}

/// The [`Found`] bits of lane bits `over | past << 8`.
#[inline(always)]
fn found_of(lanes: i32) -> Found {
    super::kernels::found_bits(lanes & 0xff != 0, lanes >> 8 != 0)
}

#[inline(always)]
unsafe fn project_impl<const WEIGHTED: bool>(
    a: XyzMut<'_>,
    b: XyzMut<'_>,
    wa: &[f32],
    wb: &[f32],
    lim: Limit,
) -> Found {
    let n = a.x.len();
    assert!(b.x.len() >= n && b.y.len() >= n && b.z.len() >= n);
    assert!(a.y.len() >= n && a.z.len() >= n);
    assert!(!WEIGHTED || (wa.len() >= n && wb.len() >= n));
    let pa = [a.x.as_mut_ptr(), a.y.as_mut_ptr(), a.z.as_mut_ptr()];
    let pb = [b.x.as_mut_ptr(), b.y.as_mut_ptr(), b.z.as_mut_ptr()];
    let w = [wa.as_ptr(), wb.as_ptr()];
    let lim = [
        _mm256_set1_ps(lim.trigger2),
        _mm256_set1_ps(lim.target),
        _mm256_set1_ps(lim.hold2),
    ];
    let mut any = 0;
    let mut i = 0;
    while i + 8 <= n {
        any |= lane8::<WEIGHTED>(pa, pb, w, i, None, lim);
        i += 8;
    }
    if i < n {
        let mask = Some(first_lanes(n - i));
        any |= lane8::<WEIGHTED>(pa, pb, w, i, mask, lim);
    }
    found_of(any)
}

/// Project springs `a[i]–b[i]`, each end moving by its weight over the two weights' sum.
#[target_feature(enable = "avx2")]
pub unsafe fn project_weighted(
    a: XyzMut<'_>,
    b: XyzMut<'_>,
    wa: &[f32],
    wb: &[f32],
    lim: Limit,
) -> Found {
    project_impl::<true>(a, b, wa, wb, lim)
}

/// Project springs `a[i]–b[i]` whose ends are all free: half each.
#[target_feature(enable = "avx2")]
pub unsafe fn project_free(a: XyzMut<'_>, b: XyzMut<'_>, lim: Limit) -> Found {
    project_impl::<false>(a, b, &[], &[], lim)
}

/// Project the springs `(2m, 2m + 1)` of one row window of whole groups of eight pairs,
/// eight at a time: sixteen points are loaded as two vectors and split into first and
/// second ends by shuffles, then put back.
#[target_feature(enable = "avx2")]
pub unsafe fn project_pairs(row: XyzMut<'_>, w: &[f32], lim: Limit) -> Found {
    let n = row.x.len();
    assert!(row.y.len() >= n && row.z.len() >= n && w.len() >= n);
    let p = [row.x.as_mut_ptr(), row.y.as_mut_ptr(), row.z.as_mut_ptr()];
    let trigger2 = _mm256_set1_ps(lim.trigger2);
    let hold2 = _mm256_set1_ps(lim.hold2);
    let target = _mm256_set1_ps(lim.target);
    let one = _mm256_set1_ps(1.0);
    let zero = _mm256_setzero_ps();
    // Within each 128-bit half: lanes 0 and 2 of both inputs, or lanes 1 and 3.
    let split = |lo: __m256, hi: __m256| {
        (
            _mm256_shuffle_ps::<0b10_00_10_00>(lo, hi),
            _mm256_shuffle_ps::<0b11_01_11_01>(lo, hi),
        )
    };
    let mut any = 0;
    let mut i = 0;
    while i + 16 <= n {
        let mut first = [zero; 3];
        let mut second = [zero; 3];
        for (axis, ptr) in p.iter().enumerate() {
            let (a, b) = split(_mm256_loadu_ps(ptr.add(i)), _mm256_loadu_ps(ptr.add(i + 8)));
            first[axis] = a;
            second[axis] = b;
        }
        let (ka, kb) = split(
            _mm256_loadu_ps(w.as_ptr().add(i)),
            _mm256_loadu_ps(w.as_ptr().add(i + 8)),
        );
        let d = [0, 1, 2].map(|k| _mm256_sub_ps(second[k], first[k]));
        let len2 = length2(d[0], d[1], d[2]);
        let wsum = _mm256_add_ps(ka, kb);
        let moves = _mm256_cmp_ps::<_CMP_GT_OQ>(wsum, zero);
        let over = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(len2, trigger2), moves);
        let past = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(len2, hold2), moves);
        any |= _mm256_movemask_ps(past) << 8;
        let bits = _mm256_movemask_ps(over);
        if bits != 0 {
            any |= bits;
            let share = _mm256_div_ps(one, _mm256_max_ps(wsum, one));
            let inv = rsqrt(len2);
            let s = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_mul_ps(target, inv)), share);
            let s = _mm256_and_ps(s, over);
            for (axis, ptr) in p.iter().enumerate() {
                let c = _mm256_mul_ps(d[axis], s);
                let a = _mm256_add_ps(first[axis], _mm256_mul_ps(c, ka));
                let b = _mm256_sub_ps(second[axis], _mm256_mul_ps(c, kb));
                _mm256_storeu_ps(ptr.add(i), _mm256_unpacklo_ps(a, b));
                _mm256_storeu_ps(ptr.add(i + 8), _mm256_unpackhi_ps(a, b));
            }
        }
        i += 16;
    }
    debug_assert_eq!(i, n, "whole groups only");
    found_of(any)
}
