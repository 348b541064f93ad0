//! Refitting the patches' boxes and normal cones each sub-step, and the test of whether the
//! last broad phase still holds.
use super::*;

simd_kernel! {
/// Whether every point of `x` is within `reach` of the same point of `y` (false for a
/// non-finite point).
pub(super) fn within(x: &Points, y: &Points, reach: f32) -> bool {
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
pub(super) struct RefitScratch {
    /// The normals of each cell's two triangles (a cell's own normal, across its diagonals,
    /// misses a cell folded along one).
    pub(super) normals: [[Vec<f32>; 3]; 2],
    /// Per cell, the sine of the most its triangles' normals can turn while no corner moves
    /// further than the margin (at least 1: any turn).
    pub(super) turns: Vec<f32>,
    pub(super) band_lo: [Vec<f32>; 3],
    pub(super) band_hi: [Vec<f32>; 3],
    pub(super) band_sum: [Vec<f32>; 3],
    pub(super) band_axis: [Vec<f32>; 3],
    pub(super) band_cos: Vec<f32>,
}

simd_kernel! {
/// Each patch's swept box and normal cone, in whole-row loops the compiler vectorises.
pub(super) fn refit(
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
pub(super) fn normals_and_turns(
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
pub(super) fn triangle_edges(now: [&[f32]; 3], q: usize, [o, e1, e2]: [usize; 3]) -> [[f32; 3]; 3] {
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
pub(super) fn least(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// The larger of two finite numbers (see [`least`]).
#[inline(always)]
pub(super) fn most(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// The box, axis and cone of each patch of one band of patch rows, from the positions now
/// and at the sub-step's start.
#[inline(always)]
pub(super) fn fit_band(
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
