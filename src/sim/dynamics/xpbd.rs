//! XPBD (Macklin, Müller and Chentanez 2016) with small steps (Macklin et al. 2019): the
//! baseline most real-time cloth uses today, run on the same cloth, forces and contacts as
//! the paper's method so the two can be compared at equal time per frame.
//!
//! Every spring is a distance constraint `C = |x_a − x_b| − l0` with a compliance `α`
//! (structural and shear: the stretch compliance; bend springs: their own). Each iteration
//! visits every spring once, Gauss–Seidel: structural, shear, then bend springs, each family
//! from the top row down and from the hoist out.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{
    simd_kernel, Family, Points, XyzMut, ANTI_DIAGONAL, BEND_HORIZONTAL, BEND_VERTICAL, DIAGONAL,
    HORIZONTAL, VERTICAL,
};
use crate::sim::mesh::cloth::ClothGrid;

/// The order XPBD visits the spring families: those along rows (structural, then bend, one
/// row at a time), then those between rows.
pub const XPBD_ORDER: [Family; 6] = [
    HORIZONTAL,
    BEND_HORIZONTAL,
    VERTICAL,
    DIAGONAL,
    ANTI_DIAGONAL,
    BEND_VERTICAL,
];

/// The Lagrange multipliers of one sub-step, one per spring (kept in per-family arrays keyed
/// by the spring's first end). Rebuilt at any time; zeroed every sub-step.
#[derive(Debug, Clone, Default)]
pub struct XpbdScratch {
    lambda: Vec<Vec<f32>>,
    phases: RowPhases,
}

/// One spring family's projection: the point weights (1 free, 0 held), the compliance term
/// `m α / h²` and the rest length.
#[derive(Debug, Clone, Copy)]
struct Projection {
    compliance: f32,
    rest: f32,
}

simd_kernel! {
    /// One XPBD update of the springs `a[i]–b[i]` (disjoint windows), with the multipliers
    /// `lambda` scaled by the point mass: `Δλ = −(C + α̃ λ) / (w_a + w_b + α̃)`.
    fn project_xpbd_rows(
        a: XyzMut<'_>,
        b: XyzMut<'_>,
        wa: &[f32],
        wb: &[f32],
        lambda: &mut [f32],
        compliance: f32,
        rest: f32,
    ) {
        let n = a.x.len();
        let (wa, wb, lambda) = (&wa[..n], &wb[..n], &mut lambda[..n]);
        let (ax, ay, az) = (&mut a.x[..n], &mut a.y[..n], &mut a.z[..n]);
        let (bx, by, bz) = (&mut b.x[..n], &mut b.y[..n], &mut b.z[..n]);
        for i in 0..n {
            let (dx, dy, dz) = (ax[i] - bx[i], ay[i] - by[i], az[i] - bz[i]);
            let len = (dx * dx + dy * dy + dz * dz).sqrt();
            let denom = wa[i] + wb[i] + compliance;
            let ok = len > 1.0e-9 && denom > 0.0;
            // One division: s = Δλ / len.
            let s = if ok {
                -(len - rest + compliance * lambda[i]) / (denom * len)
            } else {
                0.0
            };
            lambda[i] += s * len;
            let (sa, sb) = (s * wa[i], s * wb[i]);
            ax[i] += dx * sa;
            ay[i] += dy * sa;
            az[i] += dz * sa;
            bx[i] -= dx * sb;
            by[i] -= dy * sb;
            bz[i] -= dz * sb;
        }
    }
}

/// `iterations` XPBD sweeps over every spring. `compliance` is the per-kind `[structural,
/// shear, bend]` compliance in m/N and `h` the sub-step; `weights` are 1 for free points and
/// 0 for held ones (the uniform point mass cancels out of the update but scales α̃).
pub fn xpbd_project(
    ctx: &StepContext,
    positions: &mut Points,
    compliance: [f32; 3],
    iterations: u32,
    scratch: &mut XpbdScratch,
) {
    let (grid, weights, point_mass, h) = (ctx.grid, ctx.weights, ctx.point_mass, ctx.h);
    let (nx, ny) = (grid.nx, grid.ny);
    let n = grid.len();
    scratch.lambda.resize_with(XPBD_ORDER.len(), Vec::new);
    for l in &mut scratch.lambda {
        l.clear();
        l.resize(n, 0.0);
    }
    let projection = |family: Family| Projection {
        compliance: compliance[family.kind as usize] * point_mass / (h * h),
        rest: family.rest(grid.cell),
    };
    for _ in 0..iterations {
        project_within_rows(
            positions,
            weights,
            &mut scratch.lambda[..2],
            grid,
            [projection(HORIZONTAL), projection(BEND_HORIZONTAL)],
            &mut scratch.phases,
        );
        for (f, family) in XPBD_ORDER.into_iter().enumerate().skip(2) {
            let p = projection(family);
            let lambda = &mut scratch.lambda[f];
            let cols = family.columns(nx);
            // One spring row at a time from the top (Gauss–Seidel down the cloth, so a hanging
            // cloth's support reaches the bottom in one sweep); a row's springs share no point.
            for j in family.rows(ny) {
                let keys = j * nx + cols.start..j * nx + cols.end;
                let off = family.offset(nx);
                let (lo, hi) = positions.all_mut().split_at((j + family.dj) * nx);
                let a = lo.into_sub(keys.clone());
                let b_start = keys.start + off - (j + family.dj) * nx;
                let b = hi.into_sub(b_start..b_start + keys.len());
                project_xpbd_rows(
                    a,
                    b,
                    &weights[keys.clone()],
                    &weights[keys.start + off..keys.end + off],
                    &mut lambda[keys],
                    p.compliance,
                    p.rest,
                );
            }
        }
    }
}

/// Columns per period of a row's phases: the springs along rows reach 1 or 2 columns on.
const PERIOD: usize = 4;

/// A row's points regrouped by column modulo [`PERIOD`] (its phases), so the springs along the
/// row become springs between contiguous windows and run in vector lanes.
#[derive(Debug, Clone, Default)]
struct RowPhases {
    /// Column of each slot, phase by phase.
    columns: Vec<usize>,
    /// First slot of each phase, and one past the last.
    starts: Vec<usize>,
    /// Springs starting in each phase, for a reach of one column and of two.
    counts: [[usize; PERIOD]; 2],
    x: Points,
    w: Vec<f32>,
    nx: usize,
}

impl RowPhases {
    fn prepare(&mut self, nx: usize) {
        if self.nx == nx && !self.columns.is_empty() {
            return;
        }
        self.columns.clear();
        self.starts.clear();
        for q in 0..PERIOD {
            self.starts.push(self.columns.len());
            self.columns.extend((q..nx).step_by(PERIOD));
        }
        self.starts.push(self.columns.len());
        for (d, counts) in self.counts.iter_mut().enumerate() {
            for (q, count) in counts.iter_mut().enumerate() {
                *count = (q..nx).step_by(PERIOD).filter(|&c| c + d + 1 < nx).count();
            }
        }
        self.x.resize(nx);
        self.w.resize(nx, 0.0);
        self.nx = nx;
    }
}

/// The springs along rows (horizontal, then bend): in each row, springs whose column is even
/// in units of `di`, then odd, so one colour's springs share no point and run in vector lanes.
fn project_within_rows(
    positions: &mut Points,
    weights: &[f32],
    lambda: &mut [Vec<f32>],
    grid: &ClothGrid,
    projections: [Projection; 2],
    phases: &mut RowPhases,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    phases.prepare(nx);
    let RowPhases {
        columns,
        starts,
        counts,
        x: buf,
        w,
        ..
    } = phases;
    for j in 0..ny {
        let row = j * nx;
        for (slot, &c) in columns.iter().enumerate() {
            buf.x[slot] = positions.x[row + c];
            buf.y[slot] = positions.y[row + c];
            buf.z[slot] = positions.z[row + c];
            w[slot] = weights[row + c];
        }
        for (f, (di, p)) in [1usize, 2].into_iter().zip(projections).enumerate() {
            // Lambda is kept in the phases' order: slot s of row j is lambda[row + s].
            let lambda = &mut lambda[f][row..row + nx];
            for colour in 0..2 {
                for q in (0..PERIOD).filter(|q| (q / di) % 2 == colour) {
                    // Springs from phase q reach phase (q + di) mod PERIOD, one index on
                    // where that wraps.
                    let (a_start, count) = (starts[q], counts[di - 1][q]);
                    if count == 0 {
                        continue;
                    }
                    let t = q + di;
                    let b_start = starts[t % PERIOD] + t / PERIOD;
                    let (a_range, b_range) = (a_start..a_start + count, b_start..b_start + count);
                    let (wa, wb) = (&w[a_range.clone()], &w[b_range.clone()]);
                    let (a, b) = if a_range.start < b_range.start {
                        let (lo, hi) = buf.all_mut().split_at(b_range.start);
                        (lo.into_sub(a_range.clone()), hi.into_sub(0..count))
                    } else {
                        let (lo, hi) = buf.all_mut().split_at(a_range.start);
                        (hi.into_sub(0..count), lo.into_sub(b_range.clone()))
                    };
                    project_xpbd_rows(a, b, wa, wb, &mut lambda[a_range], p.compliance, p.rest);
                }
            }
        }
        for (slot, &c) in columns.iter().enumerate() {
            positions.x[row + c] = buf.x[slot];
            positions.y[row + c] = buf.y[slot];
            positions.z[row + c] = buf.z[slot];
        }
    }
}
