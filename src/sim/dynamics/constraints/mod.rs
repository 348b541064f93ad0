//! Provot's deformation constraints (inverse dynamics, Provot 1995): shorten every
//! super-elastic structural or shear spring back to `(1 + τc)·l0`, repeated until none is over.
//!
//! Springs are visited in groups that share no point, so each group is a loop of independent
//! springs run in SIMD lanes: the row springs in two colours (even and odd columns), and the
//! springs from one row to the next (columns, diagonals) one spring row at a time from the
//! top, in bands that split over threads. The pass stays Gauss–Seidel from group to group.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{
    Exec, Family, Points, Xyz, XyzMut, ANTI_DIAGONAL, DIAGONAL, HORIZONTAL, VERTICAL,
};
use crate::sim::mesh::cloth::ClothGrid;
pub use kernels::transpose_plane;
use kernels::{
    any_over, project_pairs, project_rows, project_rows_free, tether_row, Found, Limit, OVER,
    PAST_HOLD,
};

pub use hierarchy::{Hierarchy, LEVELS_ABOVE};

#[cfg(target_arch = "x86_64")]
mod avx2;
mod hierarchy;
mod kernels;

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

/// Buffers a pass reuses from sweep to sweep.
#[derive(Debug, Clone, Default)]
pub struct ConstraintScratch {
    /// Each band's points column by column (for [`RowOrder::Outward`]).
    columns: Vec<ColumnScratch>,
    /// Rows with no held point.
    free_rows: Vec<bool>,
}

/// One colour of the row springs, `(i, j)–(i + 1, j)` with `i` of the given parity, row by
/// row in bands over threads.
fn project_horizontal(
    exec: &Exec,
    grid: &ClothGrid,
    x: &mut Points,
    w: &[f32],
    parity: usize,
    lim: Limit,
) -> Found {
    let nx = grid.nx;
    let band = exec.band_rows(grid.ny) * nx;
    exec.any_band(x.all_mut(), band, |b, mut chunk| {
        let mut found: Found = 0;
        for row in 0..chunk.x.len() / nx {
            let start = b * band + row * nx + parity;
            let part = chunk.sub(row * nx + parity..(row + 1) * nx);
            found |= project_pairs(part, &w[start..start + nx - parity], lim);
        }
        found
    })
}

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

/// How a sweep orders the springs that join one row to the next (columns and diagonals).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowOrder {
    /// Spring rows top to bottom within bands of [`band_height`] rows, even bands then odd
    /// bands. A whole column settles in one sweep, as in the reference's storage order.
    #[default]
    Banded,
    /// Even spring rows, then odd ones: maximal parallelism, but a sweep moves a correction
    /// only two rows, so it lifts a hanging cloth far more slowly.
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
        project_horizontal(exec, grid, x, w, 0, lim) | project_horizontal(exec, grid, x, w, 1, lim)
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
pub fn tether(
    exec: &Exec,
    grid: &ClothGrid,
    positions: &mut Points,
    weights: &[f32],
    tau_c: f32,
) -> usize {
    let stretch = 1.0 + tau_c;
    let (nx, ny) = (grid.nx, grid.ny);
    // The anchors lie in S, which no tether moves: read once, they are what every band sees.
    let anchors: Vec<[f32; 3]> = grid
        .tether_passes
        .iter()
        .flat_map(|pass| {
            pass.anchor
                .iter()
                .map(|&s| positions.get(s as usize).to_array())
        })
        .collect();
    let rows = exec.band_rows(ny);
    let mut moved = vec![0usize; ny.div_ceil(rows)];
    // Points are independent, so running each point's tethers pass by pass, in any band,
    // gives every point the reference's sequence of operations.
    exec.any_band_with(
        positions.all_mut(),
        rows * nx,
        &mut moved,
        |b, mut band, moved| {
            let first = b * rows;
            for (k, pass) in grid.tether_passes.iter().enumerate() {
                for j in first..first + band.x.len() / nx {
                    let r = j * nx..(j + 1) * nx;
                    *moved += tether_row(
                        band.sub(r.start - first * nx..r.end - first * nx),
                        anchors[k * ny + j],
                        &pass.rest[r.clone()],
                        &weights[r],
                        stretch,
                    ) as usize;
                }
            }
            false
        },
    );
    moved.iter().sum()
}

/// A grab's own tethers: no free point may be farther from the grabbed point than
/// `(1 + τc)` times their rest distance, so the grab's pull reaches across the cloth within
/// the sub-step instead of a cell a sweep. `rest` holds each point's rest distance to the
/// grabbed point ([`grab_rest`]). Returns how many points moved.
pub fn tether_to_grab(
    grid: &ClothGrid,
    positions: &mut Points,
    weights: &[f32],
    grabbed: usize,
    rest: &[f32],
    tau_c: f32,
) -> usize {
    let anchor = positions.get(grabbed);
    let nx = grid.nx;
    (0..grid.ny)
        .map(|j| {
            let r = j * nx..(j + 1) * nx;
            tether_row(
                positions.slice_mut(r.clone()),
                [anchor.x, anchor.y, anchor.z],
                &rest[r.clone()],
                &weights[r],
                1.0 + tau_c,
            ) as usize
        })
        .sum()
}

/// Every point's rest distance to `grabbed`, for [`tether_to_grab`].
pub fn grab_rest(grid: &ClothGrid, grabbed: usize, rest: &mut Vec<f32>) {
    let g = grid.rest_positions[grabbed];
    rest.clear();
    rest.extend(grid.rest_positions.iter().map(|p| p.distance(g)));
}

/// `target` moved, if it must be, to where a point with the tethers `(anchor, rest)` can be:
/// within `(1 + τ)` times each rest distance of its anchor's position, by alternating
/// projections onto the spheres (the last one's holding exactly). A grab dragged past the
/// cloth's reach stops there instead of pulling its point out of the flag.
pub fn within_reach(
    target: glam::Vec3,
    anchors: impl Iterator<Item = (glam::Vec3, f32)> + Clone,
    tau: f32,
) -> glam::Vec3 {
    let stretch = 1.0 + tau;
    let mut p = target;
    for _ in 0..REACH_ROUNDS {
        let mut moved = false;
        for (a, rest) in anchors.clone() {
            let limit = stretch * rest;
            let d = p - a;
            let len = d.length();
            if len > limit {
                p = a + d * (limit / len);
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    p
}

/// Rounds of [`within_reach`]'s projections: the corners' two spheres meet to well under a
/// millimetre in a few.
const REACH_ROUNDS: usize = 8;
