//! Provot's deformation constraints (inverse dynamics, Provot 1995): shorten every
//! super-elastic structural or shear spring back to `(1 + τc)·l0`, repeated until none is over.
//!
//! Springs are visited in groups that share no point, so each group is a loop of independent
//! springs run in SIMD lanes: the row springs in two colours (even and odd columns), and the
//! springs from one row to the next (columns, diagonals) one spring row at a time from the
//! top, in bands that split over threads. The pass stays Gauss–Seidel from group to group.

use super::cloth::ClothGrid;
use super::lanes::{
    simd_kernel, Exec, Family, Points, Xyz, XyzMut, ANTI_DIAGONAL, DIAGONAL, HORIZONTAL, VERTICAL,
};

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

/// The limits of one family: `(1 + τc)·l0` and the squared length past which it is corrected.
#[derive(Debug, Clone, Copy)]
struct Limit {
    target: f32,
    trigger2: f32,
}

simd_kernel! {
    /// Project each spring `a[i]–b[i]` back to `target` where it is longer than the trigger;
    /// `wa`, `wb` are the ends' inverse-mass weights (0 = held). True if any was over.
    fn project_rows(a: XyzMut<'_>, b: XyzMut<'_>, wa: &[f32], wb: &[f32], lim: Limit) -> bool {
        let n = a.x.len();
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        let (wa, wb) = (&wa[..n], &wb[..n]);
        let mut found = false;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let wsum = wa[i] + wb[i];
            let over = len2 > lim.trigger2 && wsum > 0.0;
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
            found |= over;
        }
        found
    }
}

simd_kernel! {
    /// The corrections of the row springs `a[i]–b[i] = (i, i + 1)` with `i` of the given
    /// parity, into `c` (zero for the others); true if any was over. Computing every spring and
    /// masking half keeps the loop contiguous, which vectorises where a stride of two does not.
    fn row_corrections(
        a: Xyz<'_>,
        b: Xyz<'_>,
        wa: &[f32],
        wb: &[f32],
        lim: Limit,
        parity: usize,
        c: XyzMut<'_>,
    ) -> bool {
        let n = c.x.len();
        let (ax, ay, az) = (&a.x[..n], &a.y[..n], &a.z[..n]);
        let (bx, by, bz) = (&b.x[..n], &b.y[..n], &b.z[..n]);
        let (wa, wb) = (&wa[..n], &wb[..n]);
        let (cx, cy, cz) = (&mut c.x[..n], &mut c.y[..n], &mut c.z[..n]);
        let mut found = false;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let wsum = wa[i] + wb[i];
            let over = len2 > lim.trigger2 && wsum > 0.0 && (i & 1) == parity;
            let len = len2.sqrt();
            let s = (len - lim.target) / (len * wsum);
            cx[i] = if over { dx * s } else { 0.0 };
            cy[i] = if over { dy * s } else { 0.0 };
            cz[i] = if over { dz * s } else { 0.0 };
            found |= over;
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
    /// [`project_rows`] where every end is free: each moves half the excess.
    fn project_rows_free(a: XyzMut<'_>, b: XyzMut<'_>, lim: Limit) -> bool {
        let n = a.x.len();
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        let mut found = false;
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len2 = dx * dx + dy * dy + dz * dz;
            let over = len2 > lim.trigger2;
            let len = len2.sqrt();
            let s = if over { (len - lim.target) / (len * 2.0) } else { 0.0 };
            let (cx, cy, cz) = (dx * s, dy * s, dz * s);
            ax[i] += cx;
            ay[i] += cy;
            az[i] += cz;
            bx[i] -= cx;
            by[i] -= cy;
            bz[i] -= cz;
            found |= over;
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

fn limit(family: Family, cell: f32, tau_c: f32) -> Limit {
    let rest = family.rest(cell);
    let trigger = (1.0 + tau_c) * (1.0 + STRAIN_TOLERANCE) * rest;
    Limit {
        target: (1.0 + tau_c) * rest,
        trigger2: trigger * trigger,
    }
}

/// Longest row the stack buffers of [`project_horizontal`] hold (the grid's largest size).
const MAX_ROW: usize = 512;

/// One colour of the row springs: `(i, j)–(i + 1, j)` with `i` of the given parity.
fn project_horizontal(
    exec: &Exec,
    grid: &ClothGrid,
    x: &mut Points,
    w: &[f32],
    parity: usize,
    lim: Limit,
) -> bool {
    let nx = grid.nx;
    assert!(nx <= MAX_ROW, "rows are at most {MAX_ROW} points");
    let band = exec.band_rows(grid.ny) * nx;
    exec.any_band(x.all_mut(), band, |b, mut chunk| {
        // c[0] and c[nx] stay zero: the row's ends have no spring beyond them.
        let mut c = [[0.0f32; MAX_ROW + 1]; 3];
        let mut found = false;
        for row in 0..chunk.x.len() / nx {
            let start = b * band + row * nx;
            let mut xs = chunk.sub(row * nx..(row + 1) * nx);
            let [cx, cy, cz] = &mut c;
            let out = XyzMut {
                x: &mut cx[1..nx],
                y: &mut cy[1..nx],
                z: &mut cz[1..nx],
            };
            let r = xs.as_ref();
            let ws = &w[start..start + nx];
            found |= row_corrections(
                r.sub(0..nx - 1),
                r.sub(1..nx),
                &ws[..nx - 1],
                &ws[1..],
                lim,
                parity,
                out,
            );
            let lo = Xyz {
                x: &cx[..nx],
                y: &cy[..nx],
                z: &cz[..nx],
            };
            let hi = Xyz {
                x: &cx[1..nx + 1],
                y: &cy[1..nx + 1],
                z: &cz[1..nx + 1],
            };
            apply_row_corrections(xs.sub(0..nx), ws, lo, hi);
        }
        found
    })
}

/// One colour of a family joining row `j` to row `j + 1`: the springs of rows `j` with the
/// given parity.
#[allow(clippy::too_many_arguments)]
fn project_between_rows(
    exec: &Exec,
    grid: &ClothGrid,
    family: Family,
    x: &mut Points,
    w: &[f32],
    free_rows: &[bool],
    parity: usize,
    lim: Limit,
) -> bool {
    let (nx, ny) = (grid.nx, grid.ny);
    if ny <= parity + 1 {
        return false;
    }
    let cols = family.columns(nx);
    let off = family.offset(nx);
    let b_local = (cols.start as isize + family.di) as usize;
    let band = exec.band_rows(ny) * nx;
    let (_, rest) = x.all_mut().split_at(parity * nx);
    exec.any_band(rest, band, |b, mut chunk| {
        let rows = chunk.x.len() / nx;
        let mut found = false;
        for l in (0..rows.saturating_sub(1)).step_by(2) {
            let a_start = parity * nx + b * band + l * nx + cols.start;
            let a = a_start..a_start + cols.len();
            let b_range = a.start + off..a.end + off;
            let (mut first, mut second) = chunk.sub(l * nx..(l + 2) * nx).split_at(nx);
            let row = a_start / nx;
            let (pa, pb) = (
                first.sub(cols.clone()),
                second.sub(b_local..b_local + cols.len()),
            );
            found |= if free_rows[row] && free_rows[row + 1] {
                project_rows_free(pa, pb, lim)
            } else {
                project_rows(pa, pb, &w[a.clone()], &w[b_range], lim)
            };
        }
        found
    })
}

/// Whether any constrained spring with a free end is over its trigger length.
fn any_super_elastic(grid: &ClothGrid, x: &Points, w: &[f32], tau_c: f32) -> bool {
    let (nx, ny) = (grid.nx, grid.ny);
    CONSTRAINED.iter().any(|&family| {
        let lim = limit(family, grid.cell, tau_c);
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
#[allow(clippy::too_many_arguments)]
fn project_banded(
    exec: &Exec,
    grid: &ClothGrid,
    families: &[Family],
    x: &mut Points,
    w: &[f32],
    free_rows: &[bool],
    tau_c: f32,
) -> bool {
    let (nx, ny) = (grid.nx, grid.ny);
    let spring_rows = ny.saturating_sub(1);
    let bh = band_height(ny);
    let lims: Vec<Limit> = families
        .iter()
        .map(|&f| limit(f, grid.cell, tau_c))
        .collect();
    let mut found = false;
    for colour in 0..2 {
        let first = colour * bh;
        if first >= spring_rows {
            break;
        }
        let (_, rest) = x.all_mut().split_at(first * nx);
        found |= exec.any_band(rest, 2 * bh * nx, |b, mut window| {
            let top = first + 2 * b * bh;
            let rows_here = window.x.len() / nx;
            let mut found = false;
            for l in 0..bh.min(rows_here.saturating_sub(1)) {
                let j = top + l;
                if j >= spring_rows {
                    break;
                }
                for (&family, &lim) in families.iter().zip(&lims) {
                    let cols = family.columns(nx);
                    let b_local = (cols.start as isize + family.di) as usize;
                    let a = j * nx + cols.start..j * nx + cols.end;
                    let b_range = a.start + family.offset(nx)..a.end + family.offset(nx);
                    let (mut upper, mut lower) = window.sub(l * nx..(l + 2) * nx).split_at(nx);
                    let (pa, pb) = (
                        upper.sub(cols.clone()),
                        lower.sub(b_local..b_local + cols.len()),
                    );
                    found |= if free_rows[j] && free_rows[j + 1] {
                        project_rows_free(pa, pb, lim)
                    } else {
                        project_rows(pa, pb, &w[a.clone()], &w[b_range], lim)
                    };
                }
            }
            found
        });
    }
    found
}

/// One Gauss–Seidel sweep: row springs in two colours, then columns, then both diagonals
/// (in `order`); true if any spring was corrected.
fn sweep(
    exec: &Exec,
    grid: &ClothGrid,
    x: &mut Points,
    w: &[f32],
    free_rows: &[bool],
    tau_c: f32,
    order: RowOrder,
) -> bool {
    let lim = limit(HORIZONTAL, grid.cell, tau_c);
    let mut found = project_horizontal(exec, grid, x, w, 0, lim);
    found |= project_horizontal(exec, grid, x, w, 1, lim);
    match order {
        RowOrder::Banded => {
            found |= project_banded(exec, grid, &[VERTICAL], x, w, free_rows, tau_c);
            found |= project_banded(
                exec,
                grid,
                &[DIAGONAL, ANTI_DIAGONAL],
                x,
                w,
                free_rows,
                tau_c,
            );
        }
        RowOrder::RedBlack => {
            for family in [VERTICAL, DIAGONAL, ANTI_DIAGONAL] {
                let lim = limit(family, grid.cell, tau_c);
                for parity in 0..2 {
                    found |= project_between_rows(exec, grid, family, x, w, free_rows, parity, lim);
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
    exec: &Exec,
    grid: &ClothGrid,
    positions: &mut Points,
    weights: &[f32],
    tau_c: f32,
    max_iterations: u32,
) -> ConstraintReport {
    strain_limit_ordered(
        exec,
        grid,
        positions,
        weights,
        tau_c,
        max_iterations,
        RowOrder::default(),
    )
}

/// [`strain_limit`] with a chosen order for the springs between rows (for the convergence
/// measurements in the README).
pub fn strain_limit_ordered(
    exec: &Exec,
    grid: &ClothGrid,
    positions: &mut Points,
    weights: &[f32],
    tau_c: f32,
    max_iterations: u32,
    order: RowOrder,
) -> ConstraintReport {
    // Rows with no held point take the kernels without weights.
    let free_rows: Vec<bool> = weights
        .chunks(grid.nx)
        .map(|r| r.iter().all(|&w| w == 1.0))
        .collect();
    let mut iterations = 0;
    let mut sweeps = 0;
    let converged = loop {
        sweeps += 1;
        if iterations == max_iterations {
            break !any_super_elastic(grid, positions, weights, tau_c);
        }
        if !sweep(exec, grid, positions, weights, &free_rows, tau_c, order) {
            break true;
        }
        iterations += 1;
    };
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
    let mut moved = 0;
    for &(p, s, rest) in &grid.tethers {
        let (p, s) = (p as usize, s as usize);
        if weights[p] == 0.0 {
            continue;
        }
        let (xp, xs) = (positions.get(p), positions.get(s));
        let d = xp - xs;
        let limit = stretch * rest;
        let len2 = d.length_squared();
        if len2 > limit * limit {
            positions.set(p, xs + d * (limit / len2.sqrt()));
            moved += 1;
        }
    }
    moved
}
