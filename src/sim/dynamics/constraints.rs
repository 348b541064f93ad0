//! Provot's deformation constraints (inverse dynamics, Provot 1995): shorten every
//! super-elastic structural or shear spring back to `(1 + τc)·l0`, repeated until none is over.
//!
//! Springs are visited in groups that share no point, so each group is a loop of independent
//! springs run in SIMD lanes: the row springs in two colours (even and odd columns), and the
//! springs from one row to the next (columns, diagonals) one spring row at a time from the
//! top, in bands that split over threads. The pass stays Gauss–Seidel from group to group.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{
    simd_kernel, Exec, Family, Points, Xyz, XyzMut, ANTI_DIAGONAL, DIAGONAL, HORIZONTAL, VERTICAL,
};
use crate::sim::mesh::cloth::ClothGrid;

/// Relative slack over `(1 + τc)·l0` that still counts as satisfied, so rounding alone never
/// keeps the pass iterating.
pub const STRAIN_TOLERANCE: f32 = 1.0e-3;

/// What the constraint pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ConstraintReport {
    /// Passes over the springs that found and corrected at least one super-elastic spring.
    pub iterations: u32,
    /// True when no spring exceeds the limit (within tolerance) at the end.
    pub converged: bool,
    /// Sweeps over all constrained springs, the final check included (for ns per visit).
    pub sweeps: u32,
}

/// The limits of one family: `(1 + τc)·l0`, the squared length past which it is corrected,
/// and the squared length past which a sweep reports the spring as past the hold limit.
#[derive(Debug, Clone, Copy)]
struct Limit {
    target: f32,
    trigger2: f32,
    hold2: f32,
}

/// What a sweep (or one kernel of it) found: bits [`OVER`] and [`PAST_HOLD`].
type Found = u8;
/// Some spring was over its trigger, and was corrected.
const OVER: Found = 1;
/// Some spring was past the hold limit (τc) before it was corrected.
const PAST_HOLD: Found = 2;

/// The [`Found`] bits of one spring.
#[inline(always)]
fn found_bits(over: bool, past_hold: bool) -> Found {
    over as Found | (past_hold as Found) << 1
}

simd_kernel! {
    /// Project each spring `a[i]–b[i]` back to `target` where it is longer than the trigger;
    /// `wa`, `wb` are the ends' inverse-mass weights (0 = held). True if any was over.
    fn project_rows_portable(a: XyzMut<'_>, b: XyzMut<'_>, wa: &[f32], wb: &[f32], lim: Limit) -> Found {
        let n = a.x.len();
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        let (wa, wb) = (&wa[..n], &wb[..n]);
        let mut found: Found = 0;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let wsum = wa[i] + wb[i];
            let over = len2 > lim.trigger2 && wsum > 0.0;
            let past = len2 > lim.hold2 && wsum > 0.0;
            let len = len2.sqrt();
            // Unconditional stores with a zero correction: masked stores are far slower.
            let s = if over { (len - lim.target) / (len * wsum) } else { 0.0 };
            let (cx, cy, cz) = (dx * s, dy * s, dz * s);
            ax[i] += cx * wa[i];
            ay[i] += cy * wa[i];
            az[i] += cz * wa[i];
            bx[i] -= cx * wb[i];
            by[i] -= cy * wb[i];
            bz[i] -= cz * wb[i];
            found |= found_bits(over, past);
        }
        found
    }
}

simd_kernel! {
    /// The corrections `c[k] = d s` of the row springs `(k, k + 1)` of one colour, where
    /// `scale[k]` is `1 / (w_k + w_(k+1))` for the colour's springs and 0 for the others and
    /// for the phantom spring across a row's end; true if any was over.
    fn row_corrections_portable(a: Xyz<'_>, b: Xyz<'_>, scale: &[f32], lim: Limit, c: XyzMut<'_>) -> Found {
        let n = c.x.len();
        let (ax, ay, az) = (&a.x[..n], &a.y[..n], &a.z[..n]);
        let (bx, by, bz) = (&b.x[..n], &b.y[..n], &b.z[..n]);
        let scale = &scale[..n];
        let (cx, cy, cz) = (&mut c.x[..n], &mut c.y[..n], &mut c.z[..n]);
        let mut found: Found = 0;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let over = len2 > lim.trigger2 && scale[i] > 0.0;
            let past = len2 > lim.hold2 && scale[i] > 0.0;
            let len = len2.sqrt();
            let s = if over { (len - lim.target) / len * scale[i] } else { 0.0 };
            cx[i] = dx * s;
            cy[i] = dy * s;
            cz[i] = dz * s;
            found |= found_bits(over, past);
        }
        found
    }
}

simd_kernel! {
    /// Apply one colour of row corrections: point `p` gains `w (c[p] − c[p − 1])`, with `lo`
    /// holding `c[p − 1]` and `hi` holding `c[p]` (one of the two is zero, by colour).
    fn apply_row_corrections(x: XyzMut<'_>, w: &[f32], lo: Xyz<'_>, hi: Xyz<'_>) {
        let n = x.x.len();
        let w = &w[..n];
        macro_rules! axis {
            ($x:expr, $lo:expr, $hi:expr) => {{
                let (x, lo, hi) = (&mut $x[..n], &$lo[..n], &$hi[..n]);
                for i in 0..n {
                    x[i] += w[i] * (hi[i] - lo[i]);
                }
            }};
        }
        axis!(x.x, lo.x, hi.x);
        axis!(x.y, lo.y, hi.y);
        axis!(x.z, lo.z, hi.z);
    }
}

simd_kernel! {
    /// [`project_rows_portable`] where every end is free: each moves half the excess.
    fn project_rows_free_portable(a: XyzMut<'_>, b: XyzMut<'_>, lim: Limit) -> Found {
        let n = a.x.len();
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        let mut found: Found = 0;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let over = len2 > lim.trigger2;
            let past = len2 > lim.hold2;
            let len = len2.sqrt();
            let s = if over { (len - lim.target) / (len * 2.0) } else { 0.0 };
            let (cx, cy, cz) = (dx * s, dy * s, dz * s);
            ax[i] += cx;
            ay[i] += cy;
            az[i] += cz;
            bx[i] -= cx;
            by[i] -= cy;
            bz[i] -= cz;
            found |= found_bits(over, past);
        }
        found
    }
}

simd_kernel! {
    /// Whether any spring `a[i]–b[i]` with a free end is longer than the trigger.
    fn any_over(a: Xyz<'_>, b: Xyz<'_>, wa: &[f32], wb: &[f32], trigger2: f32) -> bool {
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

/// The constrained families, in the order a pass visits them.
const CONSTRAINED: [Family; 4] = [HORIZONTAL, VERTICAL, DIAGONAL, ANTI_DIAGONAL];

fn limit(family: Family, cell: f32, tau_c: f32, hold: f32) -> Limit {
    let rest = family.rest(cell);
    let trigger = (1.0 + tau_c) * (1.0 + STRAIN_TOLERANCE) * rest;
    let past = (1.0 + hold) * (1.0 + STRAIN_TOLERANCE) * rest;
    Limit {
        target: (1.0 + tau_c) * rest,
        trigger2: trigger * trigger,
        hold2: past * past,
    }
}

/// Buffers the portable row-spring kernels reuse (the AVX2 ones need none): each row
/// colour's per-spring scale, and one correction buffer per thread band.
#[derive(Debug, Clone, Default)]
pub struct ConstraintScratch {
    scale: [Vec<f32>; 2],
    corrections: Vec<Points>,
    /// Each band's points column by column (for [`RowOrder::Outward`]).
    columns: Vec<ColumnScratch>,
    /// Rows with no held point.
    free_rows: Vec<bool>,
}

impl ConstraintScratch {
    /// Fill the row springs' scales for `weights` on a grid `nx` wide.
    fn prepare(&mut self, nx: usize, weights: &[f32]) {
        for (parity, scale) in self.scale.iter_mut().enumerate() {
            scale.clear();
            scale.resize(weights.len(), 0.0);
            for (s, w) in scale.chunks_mut(nx).zip(weights.chunks(nx)) {
                for i in (parity..nx.saturating_sub(1)).step_by(2) {
                    let wsum = w[i] + w[i + 1];
                    s[i] = if wsum > 0.0 { 1.0 / wsum } else { 0.0 };
                }
            }
        }
    }
}

/// One colour of the row springs, `(i, j)–(i + 1, j)` with `i` of the given parity, over the
/// whole grid at once (the scale masks the other colour and the rows' ends).
fn project_horizontal(
    exec: &Exec,
    grid: &ClothGrid,
    x: &mut Points,
    w: &[f32],
    scratch: &mut ConstraintScratch,
    parity: usize,
    lim: Limit,
) -> Found {
    let nx = grid.nx;
    let band = exec.band_rows(grid.ny) * nx;
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        return exec.any_band(x.all_mut(), band, |b, mut chunk| {
            let mut found: Found = 0;
            for row in 0..chunk.x.len() / nx {
                let start = b * band + row * nx + parity;
                let part = chunk.sub(row * nx + parity..(row + 1) * nx);
                // SAFETY: AVX2 is present, checked just above.
                found |= unsafe { avx2::project_pairs(part, &w[start..start + nx - parity], lim) };
            }
            found
        });
    }
    let n = x.len();
    let bands = n.div_ceil(band).max(1);
    scratch.corrections.resize_with(bands, Points::default);
    let scale = &scratch.scale[parity];
    // Blocks of whole rows small enough that the corrections stay in the L1 cache.
    let block = (CORRECTION_BLOCK / nx).max(1) * nx;
    exec.any_band_with(
        x.all_mut(),
        band,
        &mut scratch.corrections,
        |b, mut chunk, c| {
            let mut found: Found = 0;
            let mut start_in_band = 0;
            while start_in_band < chunk.x.len() {
                let len = block.min(chunk.x.len() - start_in_band);
                let start = b * band + start_in_band;
                let mut part = chunk.sub(start_in_band..start_in_band + len);
                // c[0] and c[len] stay zero: nothing pulls across a block's first or last point.
                c.resize(len + 1);
                c.x[0] = 0.0;
                c.y[0] = 0.0;
                c.z[0] = 0.0;
                found |= {
                    let r = part.as_ref();
                    row_corrections_portable(
                        r.sub(0..len - 1),
                        r.sub(1..len),
                        &scale[start..start + len - 1],
                        lim,
                        c.slice_mut(1..len),
                    )
                };
                c.x[len] = 0.0;
                c.y[len] = 0.0;
                c.z[len] = 0.0;
                apply_row_corrections(
                    part.sub(0..len),
                    &w[start..start + len],
                    c.slice(0..len),
                    c.slice(1..len + 1),
                );
                start_in_band += len;
            }
            found
        },
    )
}

/// Points per block of [`project_horizontal`]: three correction arrays of this many floats
/// fit in the L1 cache beside the positions.
const CORRECTION_BLOCK: usize = 2048;

/// What every sweep of one constraint pass reads.
struct Pass<'a> {
    exec: &'a Exec,
    grid: &'a ClothGrid,
    /// 0 for a held point, 1 for a free one.
    weights: &'a [f32],
    /// Rows with no held point (they take the kernels without weights).
    free_rows: &'a [bool],
    tau_c: f32,
    /// The strain a sweep reports springs past (see [`Budget`]).
    hold: f32,
}

/// One colour of a family joining row `j` to row `j + 1`: the springs of rows `j` with the
/// given parity.
fn project_between_rows(
    pass: &Pass,
    family: Family,
    x: &mut Points,
    parity: usize,
    lim: Limit,
) -> Found {
    let (exec, grid, w, free_rows) = (pass.exec, pass.grid, pass.weights, pass.free_rows);
    let (nx, ny) = (grid.nx, grid.ny);
    if ny <= parity + 1 {
        return 0;
    }
    let band = exec.band_rows(ny) * nx;
    let (_, rest) = x.all_mut().split_at(parity * nx);
    exec.any_band(rest, band, |b, mut chunk| {
        let rows = chunk.x.len() / nx;
        let mut found: Found = 0;
        for l in (0..rows.saturating_sub(1)).step_by(2) {
            let j = parity + b * band / nx + l;
            let rows = chunk.sub(l * nx..(l + 2) * nx);
            found |= project_spring_row(rows, j, family, lim, w, free_rows, nx);
        }
        found
    })
}

/// The springs of `family` from grid row `j` to row `j + 1`, given those two rows of points.
fn project_spring_row(
    rows: XyzMut<'_>,
    j: usize,
    family: Family,
    lim: Limit,
    w: &[f32],
    free_rows: &[bool],
    nx: usize,
) -> Found {
    let cols = family.columns(nx);
    let b_local = (cols.start as isize + family.di) as usize;
    let a = j * nx + cols.start..j * nx + cols.end;
    let b = a.start + family.offset(nx)..a.end + family.offset(nx);
    let (mut upper, mut lower) = rows.split_at(nx);
    let (pa, pb) = (
        upper.sub(cols.clone()),
        lower.sub(b_local..b_local + cols.len()),
    );
    if free_rows[j] && free_rows[j + 1] {
        project_rows_free(pa, pb, lim)
    } else {
        project_rows(pa, pb, &w[a], &w[b], lim)
    }
}

/// Whether any constrained spring with a free end is over its trigger length.
fn any_super_elastic(grid: &ClothGrid, x: &Points, w: &[f32], tau_c: f32) -> bool {
    let (nx, ny) = (grid.nx, grid.ny);
    CONSTRAINED.iter().any(|&family| {
        let lim = limit(family, grid.cell, tau_c, tau_c);
        let cols = family.columns(nx);
        let off = family.offset(nx);
        family.rows(ny).any(|j| {
            let a = j * nx + cols.start..j * nx + cols.end;
            let b = a.start + off..a.end + off;
            any_over(
                x.slice(a.clone()),
                x.slice(b.clone()),
                &w[a],
                &w[b],
                lim.trigger2,
            )
        })
    })
}

/// The springs along rows, column by column from the hoist: each band of rows is copied
/// column by column, so each column's springs to the next join two contiguous windows. Rows
/// are independent here, so bands run beside each other with the same result on any thread
/// count.
fn project_outward(
    exec: &Exec,
    grid: &ClothGrid,
    x: &mut Points,
    w: &[f32],
    scratch: &mut ConstraintScratch,
    lim: Limit,
) -> Found {
    let nx = grid.nx;
    let rows = exec.band_rows(grid.ny);
    scratch
        .columns
        .resize_with(grid.ny.div_ceil(rows), ColumnScratch::default);
    exec.any_band_with(
        x.all_mut(),
        rows * nx,
        &mut scratch.columns,
        |b, mut band, s| {
            let ny = band.x.len() / nx;
            let first = b * rows * nx;
            let (t, tw) = (&mut s.points, &mut s.weights);
            t.resize(nx * ny);
            tw.resize(nx * ny, 0.0);
            transpose(band.as_ref(), t.all_mut(), ny, nx);
            transpose_plane(&w[first..first + nx * ny], tw, ny, nx);
            let mut found: Found = 0;
            for i in 0..nx - 1 {
                let (lo, hi) = t.all_mut().split_at((i + 1) * ny);
                let a = lo.into_sub(i * ny..(i + 1) * ny);
                let b = hi.into_sub(0..ny);
                found |= project_rows(
                    a,
                    b,
                    &tw[i * ny..(i + 1) * ny],
                    &tw[(i + 1) * ny..(i + 2) * ny],
                    lim,
                );
            }
            if found & OVER != 0 {
                transpose(t.slice(0..nx * ny), band.sub(0..nx * ny), nx, ny);
            }
            found
        },
    )
}

/// One band's points column by column, and their weights (for [`RowOrder::Outward`]).
#[derive(Debug, Clone, Default)]
struct ColumnScratch {
    points: Points,
    weights: Vec<f32>,
}

/// Copy `from`, `rows` rows of `cols` points, into `to` column by column.
fn transpose(from: Xyz<'_>, to: XyzMut<'_>, rows: usize, cols: usize) {
    transpose_plane(from.x, to.x, rows, cols);
    transpose_plane(from.y, to.y, rows, cols);
    transpose_plane(from.z, to.z, rows, cols);
}

/// `to[i · rows + j] = from[j · cols + i]`: one coordinate (or the weights) of a band, column
/// by column; eight by eight in AVX2 registers where the processor has them.
pub fn transpose_plane(from: &[f32], to: &mut [f32], rows: usize, cols: usize) {
    assert!(from.len() >= rows * cols && to.len() >= rows * cols);
    let mut done = (0, 0);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above; both slices hold `rows · cols`.
        done = unsafe { avx2::transpose_tiles(from, to, rows, cols) };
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

/// How a sweep orders the springs that join one row to the next (columns and diagonals).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowOrder {
    /// Spring rows top to bottom within bands of [`band_height`] rows, even bands then odd
    /// bands. A whole column settles in one sweep, as in the reference's storage order.
    #[default]
    Banded,
    /// Even spring rows, then odd ones: maximal parallelism, but a sweep moves a correction
    /// only two rows (measured: far slower to lift a hanging cloth).
    RedBlack,
    /// As `Banded`, and the springs along rows too go in order, column by column from the
    /// hoist out, instead of in two colours: a correction then crosses the whole width in
    /// one sweep, as one crosses the height (drape's preset).
    Outward,
}

/// Spring rows per band of [`RowOrder::Banded`]: the whole mesh up to 64 rows (one band, so
/// the order is exactly top to bottom), else 32, so bands of one colour can share threads.
/// Fixed by the mesh alone, so results do not depend on the thread count.
pub fn band_height(ny: usize) -> usize {
    if ny <= 64 {
        ny
    } else {
        32
    }
}

/// The springs of `families` between rows, spring row by spring row from the top, in bands of
/// [`band_height`]: even bands, then odd bands (which share no point with each other).
fn project_banded(pass: &Pass, families: &[Family], x: &mut Points) -> Found {
    let (exec, grid, w, free_rows) = (pass.exec, pass.grid, pass.weights, pass.free_rows);
    let (tau_c, hold) = (pass.tau_c, pass.hold);
    let (nx, ny) = (grid.nx, grid.ny);
    let spring_rows = ny.saturating_sub(1);
    let bh = band_height(ny);
    let lims: Vec<Limit> = families
        .iter()
        .map(|&f| limit(f, grid.cell, tau_c, hold))
        .collect();
    let mut found: Found = 0;
    for colour in 0..2 {
        let first = colour * bh;
        if first >= spring_rows {
            break;
        }
        let (_, rest) = x.all_mut().split_at(first * nx);
        found |= exec.any_band(rest, 2 * bh * nx, |b, mut window| {
            let top = first + 2 * b * bh;
            let rows_here = window.x.len() / nx;
            let mut found: Found = 0;
            for l in 0..bh.min(rows_here.saturating_sub(1)) {
                let j = top + l;
                if j >= spring_rows {
                    break;
                }
                for (&family, &lim) in families.iter().zip(&lims) {
                    let rows = window.sub(l * nx..(l + 2) * nx);
                    found |= project_spring_row(rows, j, family, lim, w, free_rows, nx);
                }
            }
            found
        });
    }
    found
}

/// One Gauss–Seidel sweep: row springs in two colours, then columns, then both diagonals
/// (in `order`); true if any spring was corrected.
fn sweep(pass: &Pass, x: &mut Points, scratch: &mut ConstraintScratch, order: RowOrder) -> Found {
    let (exec, grid, w, tau_c) = (pass.exec, pass.grid, pass.weights, pass.tau_c);
    let lim = limit(HORIZONTAL, grid.cell, tau_c, pass.hold);
    let mut found = if order == RowOrder::Outward {
        project_outward(exec, grid, x, w, scratch, lim)
    } else {
        project_horizontal(exec, grid, x, w, scratch, 0, lim)
            | project_horizontal(exec, grid, x, w, scratch, 1, lim)
    };
    match order {
        RowOrder::Banded | RowOrder::Outward => {
            found |= project_banded(pass, &[VERTICAL], x);
            found |= project_banded(pass, &[DIAGONAL, ANTI_DIAGONAL], x);
        }
        RowOrder::RedBlack => {
            for family in [VERTICAL, DIAGONAL, ANTI_DIAGONAL] {
                let lim = limit(family, grid.cell, tau_c, pass.hold);
                for parity in 0..2 {
                    found |= project_between_rows(pass, family, x, parity, lim);
                }
            }
        }
    }
    found
}

/// Run the constraint pass over structural and shear springs, at most `max_iterations` times.
///
/// `weights` are the points' inverse-mass weights: 0 for a held point, which never moves (a
/// spring with one held end moves only its free end, and one with two is left alone), 1 for
/// a free one. Each sweep visits the eight colours in a fixed order, so the result is
/// deterministic and independent of the thread count.
pub fn strain_limit(
    ctx: &StepContext,
    positions: &mut Points,
    tau_c: f32,
    max_iterations: u32,
    scratch: &mut ConstraintScratch,
) -> ConstraintReport {
    strain_limit_ordered(
        ctx,
        positions,
        tau_c,
        max_iterations,
        scratch,
        RowOrder::default(),
    )
}

/// [`strain_limit`] with a chosen order of the springs (the `drape` preset's outward order,
/// and the alternatives measured in the README).
pub fn strain_limit_ordered(
    ctx: &StepContext,
    positions: &mut Points,
    tau_c: f32,
    max_iterations: u32,
    scratch: &mut ConstraintScratch,
    order: RowOrder,
) -> ConstraintReport {
    let budget = Budget {
        iterations: max_iterations,
        extra: 0,
        hold: tau_c,
    };
    strain_limit_budget(ctx, positions, tau_c, budget, scratch, order)
}

/// How many sweeps a constraint pass may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Sweeps taken while any spring is over the pass's limit.
    pub iterations: u32,
    /// Sweeps more, taken only while the last sweep met a spring past `hold` (before
    /// correcting it): the pass works harder only while the cloth is torn at. With 0 the
    /// pass checks for springs over its limit after the last sweep, as the paper's does.
    pub extra: u32,
    /// The strain that calls for the extra sweeps (τc).
    pub hold: f32,
}

/// [`strain_limit_ordered`] with a budget of extra sweeps for a cloth torn past `hold`.
/// Reports convergence as no spring past `hold` in the last sweep when `extra` > 0.
pub fn strain_limit_budget(
    ctx: &StepContext,
    positions: &mut Points,
    tau_c: f32,
    budget: Budget,
    scratch: &mut ConstraintScratch,
    order: RowOrder,
) -> ConstraintReport {
    let (exec, grid, weights) = (ctx.exec, ctx.grid, ctx.weights);
    if !has_avx2() {
        scratch.prepare(grid.nx, weights);
    }
    // Rows with no held point take the kernels without weights.
    let mut free_rows = std::mem::take(&mut scratch.free_rows);
    free_rows.clear();
    free_rows.extend(
        weights
            .chunks(grid.nx)
            .map(|r| r.iter().fold(true, |all, &w| all & (w == 1.0))),
    );
    let pass = Pass {
        exec,
        grid,
        weights,
        free_rows: &free_rows,
        tau_c,
        hold: budget.hold,
    };
    let (mut iterations, mut sweeps) = (0, 0);
    let mut last: Found = PAST_HOLD;
    let converged = loop {
        if budget.extra == 0 {
            sweeps += 1;
            if iterations == budget.iterations {
                break !any_super_elastic(grid, positions, weights, tau_c);
            }
        } else {
            if iterations >= budget.iterations && last & PAST_HOLD == 0 {
                break true;
            }
            if iterations == budget.iterations + budget.extra {
                break false;
            }
            sweeps += 1;
        }
        last = sweep(&pass, positions, scratch, order);
        if last & OVER == 0 {
            break true;
        }
        iterations += 1;
    };
    scratch.free_rows = free_rows;
    ConstraintReport {
        iterations,
        converged,
        sweeps,
    }
}

/// Long-range attachments (tethers; Kim, Chentanez and Müller 2012): no point may be farther
/// from its anchor in S than `(1 + τc)` times their rest distance. Moves the free point only,
/// as Provot's rule does for a spring with one held end. An addition to the paper, switched
/// by `Params::tethers`; it lets the capped pass hold a hanging cloth's weight.
pub fn tether(grid: &ClothGrid, positions: &mut Points, weights: &[f32], tau_c: f32) -> usize {
    let stretch = 1.0 + tau_c;
    let nx = grid.nx;
    let mut moved = 0;
    // Points are independent (anchors are held), so running each point's tethers pass by pass
    // gives every point the reference's sequence of operations.
    for pass in &grid.tether_passes {
        for j in 0..grid.ny {
            let anchor = positions.get(pass.anchor[j] as usize);
            let r = j * nx..(j + 1) * nx;
            moved += tether_row(
                positions.slice_mut(r.clone()),
                [anchor.x, anchor.y, anchor.z],
                &pass.rest[r.clone()],
                &weights[r],
                stretch,
            ) as usize;
        }
    }
    moved
}

simd_kernel! {
    /// Pull each free point of a row with a tether back within `stretch · rest` of `anchor`.
    /// Returns how many moved.
    fn tether_row(x: XyzMut<'_>, anchor: [f32; 3], rest: &[f32], w: &[f32], stretch: f32) -> u32 {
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

static PORTABLE_ONLY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Use the portable constraint kernels even where AVX2 is present: for testing the path other
/// processors take. Set it before stepping; it is global to the process.
pub fn use_portable_kernels(on: bool) {
    PORTABLE_ONLY.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the hand-written AVX2 kernels run here.
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed)
            && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The projection of springs `a[i]–b[i]` between two rows with weights: AVX2 with a refined
/// reciprocal square root where the processor has it, else the portable kernel.
fn project_rows(a: XyzMut<'_>, b: XyzMut<'_>, wa: &[f32], wb: &[f32], lim: Limit) -> Found {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::project_weighted(a, b, wa, wb, lim) };
    }
    project_rows_portable(a, b, wa, wb, lim)
}

/// [`project_rows`] where every end is free.
fn project_rows_free(a: XyzMut<'_>, b: XyzMut<'_>, lim: Limit) -> Found {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::project_free(a, b, lim) };
    }
    project_rows_free_portable(a, b, lim)
}

/// Hand-written AVX2 kernels for the pass: the square root and division of the portable
/// kernels are the bottleneck (both run on the one divider), so these use a reciprocal
/// square root from the float's bits refined by one Newton step (about 17 bits), and skip the
/// stores of any eight springs none of which is over. Results differ from the portable
/// kernels in the last bits, and are the same on every run and thread count.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Found, Limit};
    use crate::sim::kernels::lanes::XyzMut;
    use std::arch::x86_64::*;

    /// The whole eight-by-eight tiles of [`super::transpose_plane`]; returns the rows and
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
        super::found_bits(lanes & 0xff != 0, lanes >> 8 != 0)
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

    /// Project the springs `(2m, 2m + 1)` of one row window, eight at a time: sixteen points
    /// are loaded as two vectors and split into first and second ends by shuffles, then put
    /// back. The last few pairs (fewer than eight, fixed by the row's length) use the
    /// portable formula.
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
        found_of(any) | project_pairs_tail(p, &w[..n], lim, i)
    }

    /// The pairs of [`project_pairs`] from `start` on, fewer than eight, with the portable
    /// formula.
    ///
    /// # Safety
    /// `p` are the row's three axes, each `w.len()` long.
    unsafe fn project_pairs_tail(p: [*mut f32; 3], w: &[f32], lim: Limit, start: usize) -> Found {
        let n = w.len();
        let mut found = 0;
        let mut i = start;
        let (x, y, z) = (p[0], p[1], p[2]);
        while i + 2 <= n {
            let (a, b) = (i, i + 1);
            let (dx, dy, dz) = (
                *x.add(b) - *x.add(a),
                *y.add(b) - *y.add(a),
                *z.add(b) - *z.add(a),
            );
            let len2 = dx * dx + dy * dy + dz * dz;
            let wsum = w[a] + w[b];
            found |= super::found_bits(false, len2 > lim.hold2 && wsum > 0.0);
            if len2 > lim.trigger2 && wsum > 0.0 {
                found |= super::OVER;
                let len = len2.sqrt();
                let s = (len - lim.target) / (len * wsum);
                let (cx, cy, cz) = (dx * s, dy * s, dz * s);
                *x.add(a) += cx * w[a];
                *y.add(a) += cy * w[a];
                *z.add(a) += cz * w[a];
                *x.add(b) -= cx * w[b];
                *y.add(b) -= cy * w[b];
                *z.add(b) -= cz * w[b];
            }
            i += 2;
        }
        found
    }
}
