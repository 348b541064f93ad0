//! Angle smoothing against zigzags (paper §3.2, eq. 7):
//! `P'_i = α P_i + (1 − α) (P_{i−1} + P_{i+1}) / 2` along rows and columns.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{banded_points, simd_kernel, Exec, Points, Xyz, XyzMut};
use crate::sim::mesh::cloth::ClothGrid;

simd_kernel! {
    /// Interior points: `out = c α + ((l + r + u + d) / 4) (1 − α)` where free.
    fn smooth_four(out: XyzMut<'_>, c: Xyz<'_>, n: [Xyz<'_>; 4], w: &[f32], alpha: f32) {
        let len = out.x.len();
        let [l, r, u, d] = n;
        let beta = 1.0 - alpha;
        macro_rules! axis {
            ($o:expr, $c:expr, $l:expr, $r:expr, $u:expr, $d:expr) => {{
                let (o, c) = (&mut $o[..len], &$c[..len]);
                let (l, r, u, d) = (&$l[..len], &$r[..len], &$u[..len], &$d[..len]);
                let w = &w[..len];
                for i in 0..len {
                    let mid = (l[i] + r[i] + u[i] + d[i]) * 0.25;
                    o[i] = if w[i] > 0.0 { c[i] * alpha + mid * beta } else { c[i] };
                }
            }};
        }
        axis!(out.x, c.x, l.x, r.x, u.x, d.x);
        axis!(out.y, c.y, l.y, r.y, u.y, d.y);
        axis!(out.z, c.z, l.z, r.z, u.z, d.z);
    }
}

simd_kernel! {
    /// Edge points: `out = c α + ((p + q) / 2) (1 − α)` where free.
    fn smooth_two(out: XyzMut<'_>, c: Xyz<'_>, p: Xyz<'_>, q: Xyz<'_>, w: &[f32], alpha: f32) {
        let len = out.x.len();
        let beta = 1.0 - alpha;
        macro_rules! axis {
            ($o:expr, $c:expr, $p:expr, $q:expr) => {{
                let (o, c, p, q) = (&mut $o[..len], &$c[..len], &$p[..len], &$q[..len]);
                let w = &w[..len];
                for i in 0..len {
                    let mid = (p[i] + q[i]) * 0.5;
                    o[i] = if w[i] > 0.0 { c[i] * alpha + mid * beta } else { c[i] };
                }
            }};
        }
        axis!(out.x, c.x, p.x, q.x);
        axis!(out.y, c.y, p.y, q.y);
        axis!(out.z, c.z, p.z, q.z);
    }
}

/// Pull each free point toward the midpoint of its row and column neighbours.
///
/// α is the weight a point keeps of itself (1 leaves the cloth untouched). A point with two
/// neighbours in both directions uses the mean of the two midpoints; on an edge, the one
/// direction it has; corners and held points (`weights[i] == 0`) stay. New positions are
/// computed from a copy (`scratch`), so the result does not depend on the order points are
/// visited. Agrees bit for bit with [`crate::sim::reference::smooth_angles`].
pub fn smooth_angles(ctx: &StepContext, positions: &mut Points, alpha: f32, scratch: &mut Points) {
    let (exec, grid, weights) = (ctx.exec, ctx.grid, ctx.weights);
    if alpha >= 1.0 {
        return;
    }
    let (nx, ny) = (grid.nx, grid.ny);
    scratch.copy_from(positions);
    let old = &*scratch;
    banded_points(exec, nx, ny, positions, |mut part, range| {
        for j in range.start / nx..range.end / nx {
            let row = j * nx;
            let local = row - range.start;
            let at = |lo: usize, hi: usize| row + lo..row + hi;
            let interior_row = j > 0 && j + 1 < ny;
            if nx >= 3 {
                let mid = at(1, nx - 1);
                let (l, r) = (at(0, nx - 2), at(2, nx));
                let out = part.sub(local + 1..local + nx - 1);
                if interior_row {
                    let (u, d) = (mid.start - nx..mid.end - nx, mid.start + nx..mid.end + nx);
                    let n = [old.slice(l), old.slice(r), old.slice(u), old.slice(d)];
                    smooth_four(out, old.slice(mid.clone()), n, &weights[mid], alpha);
                } else {
                    let (l, r) = (old.slice(l), old.slice(r));
                    smooth_two(out, old.slice(mid.clone()), l, r, &weights[mid], alpha);
                }
            }
            if interior_row {
                for i in [0, nx - 1] {
                    let p = row + i;
                    let (u, d) = (old.slice(p - nx..p - nx + 1), old.slice(p + nx..p + nx + 1));
                    let out = part.sub(local + i..local + i + 1);
                    smooth_two(out, old.slice(p..p + 1), u, d, &weights[p..p + 1], alpha);
                }
            }
        }
    });
}

simd_kernel! {
    /// Where smoothing moved a point from `before` to `after` and so made it faster against
    /// its sub-step `start`, the `shift` of `start` that gives it back the speed it had.
    fn cap_speed(shift: XyzMut<'_>, start: Xyz<'_>, after: Xyz<'_>, before: Xyz<'_>) {
        let n = shift.x.len();
        let (dx, dy, dz) = (&mut shift.x[..n], &mut shift.y[..n], &mut shift.z[..n]);
        let (sx, sy, sz) = (&start.x[..n], &start.y[..n], &start.z[..n]);
        let (ax, ay, az) = (&after.x[..n], &after.y[..n], &after.z[..n]);
        let (bx, by, bz) = (&before.x[..n], &before.y[..n], &before.z[..n]);
        for i in 0..n {
            let (vx, vy, vz) = (ax[i] - sx[i], ay[i] - sy[i], az[i] - sz[i]);
            let (ux, uy, uz) = (bx[i] - sx[i], by[i] - sy[i], bz[i] - sz[i]);
            let now2 = vx * vx + vy * vy + vz * vz;
            let was2 = ux * ux + uy * uy + uz * uz;
            // Unconditional stores, of 0 where nothing changes.
            let lose = if now2 > was2 { 1.0 - (was2 / now2).sqrt() } else { 0.0 };
            dx[i] = vx * lose;
            dy[i] = vy * lose;
            dz[i] = vz * lose;
        }
    }
}

/// Let smoothing slow or turn points but never speed them up: where its displacements
/// (`before` → `after`) made a point faster against its sub-step `start`, `shift` gets the
/// move of `start` that keeps the point at the speed it had (`smoothing_never_speeds`).
/// Without it, smoothing every sub-step feeds a hanging flag energy faster than the air
/// takes it out.
pub fn never_speed_up(
    exec: &Exec,
    grid: &ClothGrid,
    shift: &mut Points,
    start: &Points,
    after: &Points,
    before: &Points,
) {
    banded_points(exec, grid.nx, grid.ny, shift, |part, r| {
        let (s, a, b) = (
            start.slice(r.clone()),
            after.slice(r.clone()),
            before.slice(r),
        );
        cap_speed(part, s, a, b);
    });
}

/// Take smoothing's net push out of the velocities it makes: shift every free point's
/// sub-step start by the mean over the free points of what smoothing's displacements
/// (`after − before`) still add to the velocities past the `shift` already there (the
/// cap of `never_speed_up`, or zero). Smoothing then keeps the cloth's momentum
/// (`smoothing_keeps_momentum`, for a cloth nothing holds) and cannot move it along, while
/// its pull on zigzags still damps them. Only what the cap left is taken, so the capped
/// part is not taken out twice (a drag on the cloth's fall).
pub fn keep_momentum(shift: &mut Points, after: &Points, before: &Points, weights: &[f32]) {
    let mean = free_mean(weights, |i| {
        [
            after.x[i] - before.x[i] - shift.x[i],
            after.y[i] - before.y[i] - shift.y[i],
            after.z[i] - before.z[i] - shift.z[i],
        ]
    });
    move_free(shift, weights, mean);
}

/// Take smoothing's net move out of a free cloth's positions: every free point of `after`
/// goes back by the mean over the free points of `after − before`. Smoothing is the
/// cloth's own doing and cannot move its centre; on a pile lying on the ground its net push
/// would otherwise creep the pile along, every point carrying the speed that
/// [`keep_momentum`] takes back each sub-step.
pub fn hold_centre(after: &mut Points, before: &Points, weights: &[f32]) {
    let mean = free_mean(weights, |i| {
        [
            after.x[i] - before.x[i],
            after.y[i] - before.y[i],
            after.z[i] - before.z[i],
        ]
    });
    move_free(after, weights, mean.map(|m| -m));
}

/// The mean of `of(i)` over the free points (`weights[i] > 0`), summed in f64 in index
/// order; zero when no point is free.
fn free_mean(weights: &[f32], of: impl Fn(usize) -> [f32; 3]) -> [f32; 3] {
    let (mut sum, mut free) = ([0.0f64; 3], 0usize);
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            let d = of(i);
            for a in 0..3 {
                sum[a] += f64::from(d[a]);
            }
            free += 1;
        }
    }
    if free == 0 {
        return [0.0; 3];
    }
    sum.map(|s| (s / free as f64) as f32)
}

/// Move every free point of `x` by `by`.
fn move_free(x: &mut Points, weights: &[f32], by: [f32; 3]) {
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            x.x[i] += by[0];
            x.y[i] += by[1];
            x.z[i] += by[2];
        }
    }
}
