//! The time integrators: Kang et al.'s approximate implicit step (paper eq. 1–4) and
//! symplectic Euler as the explicit baseline.

use crate::sim::dynamics::forces::add_scaled;
use crate::sim::dynamics::forces::force_band_rows;
use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{
    banded_points, simd_kernel, Band, Exec, Points, Xyz, XyzMut, SPRING_ORDER,
};
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;

/// A point whose velocity at the end of this step is fixed in advance (a kinematic pole or
/// grab); its neighbours see that velocity change in the implicit sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prescribed {
    /// The point.
    pub point: u32,
    /// Its velocity after the step, m/s.
    pub velocity: Vec3,
}

/// Scratch buffers the Kang step reuses between frames, so stepping allocates nothing. The
/// denominators depend only on the mesh and the step's constants, so they are kept until
/// those change.
#[derive(Debug, Clone, Default)]
pub struct KangScratch {
    /// Each point's own estimate, on the grid padded by two zero rows and columns each side,
    /// so a neighbour outside the grid reads zero.
    dv_star: Points,
    dv_star_for: (usize, usize),
    neighbour_sum: Points,
    denominator: Vec<f32>,
    denominator_key: Option<(usize, [u32; 6])>,
}

simd_kernel! {
    wide
    /// Each point's own estimate `Δv* = F h / denominator`.
    fn own_estimate_row(out: XyzMut<'_>, f: Xyz<'_>, denom: &[f32], h: f32) {
        let n = out.x.len();
        let (fx, fy, fz, d) = (&f.x[..n], &f.y[..n], &f.z[..n], &denom[..n]);
        let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
        for i in 0..n {
            let s = h / d[i];
            ox[i] = fx[i] * s;
            oy[i] = fy[i] * s;
            oz[i] = fz[i] * s;
        }
    }
}

simd_kernel! {
    wide
    /// `v += (F h + Σ) / denominator`.
    fn velocity_row(v: XyzMut<'_>, f: Xyz<'_>, sum: Xyz<'_>, denom: &[f32], h: f32) {
        let n = v.x.len();
        let (fx, fy, fz, d) = (&f.x[..n], &f.y[..n], &f.z[..n], &denom[..n]);
        let (sx, sy, sz) = (&sum.x[..n], &sum.y[..n], &sum.z[..n]);
        let (vx, vy, vz) = (&mut v.x[..n], &mut v.y[..n], &mut v.z[..n]);
        for i in 0..n {
            vx[i] += (fx[i] * h + sx[i]) / d[i];
            vy[i] += (fy[i] * h + sy[i]) / d[i];
            vz[i] += (fz[i] * h + sz[i]) / d[i];
        }
    }
}

simd_kernel! {
    wide
    /// `v += (F h + Σ) / denominator + E · scale`: Kang's step on the springs' forces `F`, and
    /// the external forces `E` added explicitly.
    fn velocity_row_split(
        v: XyzMut<'_>,
        f: Xyz<'_>,
        sum: Xyz<'_>,
        denom: &[f32],
        h: f32,
        e: Xyz<'_>,
        scale: f32,
    ) {
        let n = v.x.len();
        let (fx, fy, fz, d) = (&f.x[..n], &f.y[..n], &f.z[..n], &denom[..n]);
        let (sx, sy, sz) = (&sum.x[..n], &sum.y[..n], &sum.z[..n]);
        let (ex, ey, ez) = (&e.x[..n], &e.y[..n], &e.z[..n]);
        let (vx, vy, vz) = (&mut v.x[..n], &mut v.y[..n], &mut v.z[..n]);
        for i in 0..n {
            vx[i] += (fx[i] * h + sx[i]) / d[i] + ex[i] * scale;
            vy[i] += (fy[i] * h + sy[i]) / d[i] + ey[i] * scale;
            vz[i] += (fz[i] * h + sz[i]) / d[i] + ez[i] * scale;
        }
    }
}

simd_kernel! {
    wide
    /// `v += F · scale` (symplectic Euler's velocity update).
    fn explicit_velocity_row(v: XyzMut<'_>, f: Xyz<'_>, scale: f32) {
        let n = v.x.len();
        let (fx, fy, fz) = (&f.x[..n], &f.y[..n], &f.z[..n]);
        let (vx, vy, vz) = (&mut v.x[..n], &mut v.y[..n], &mut v.z[..n]);
        for i in 0..n {
            vx[i] += fx[i] * scale;
            vy[i] += fy[i] * scale;
            vz[i] += fz[i] * scale;
        }
    }
}

/// One approximate implicit step (eq. 4) followed by `v += Δv, x += h·v` (eq. 1).
///
/// Each point's own estimate `Δv* = F h / (m + h C + h² K)` is refined once with its spring
/// neighbours' estimates: `Δv = (F h + Σ_j (h c + h² k_ij) Δv*_j) / (m + h C + h² K)`, where
/// `K = Σ_j k_ij` and `C` sums the damping `c` of the point's springs (damping enters the
/// sweep as Baraff–Witkin's velocity Jacobian, so it is stable at any size). Agrees bit for
/// bit with [`crate::sim::reference::kang_step`].
pub fn kang_step(
    ctx: &StepContext,
    forces: &Points,
    prescribed: &[Prescribed],
    positions: &mut Points,
    velocities: &mut Points,
    scratch: &mut KangScratch,
) {
    kang_step_split(
        ctx, forces, None, prescribed, positions, velocities, scratch,
    );
}

/// Kang's step on the spring forces `forces`, with the external forces `external` (gravity,
/// air, wind, the pole's push), when given, added explicitly as `h E / m`. Kang's step alone
/// divides every force by `m + h C + h² K`, which slows a stiff cloth's fall under gravity by
/// that factor; non-stiff forces need no implicit treatment. With `None` this is
/// [`kang_step`].
pub fn kang_step_split(
    ctx: &StepContext,
    forces: &Points,
    external: Option<&Points>,
    prescribed: &[Prescribed],
    positions: &mut Points,
    velocities: &mut Points,
    scratch: &mut KangScratch,
) {
    let (exec, grid, point_mass, h) = (ctx.exec, ctx.grid, ctx.point_mass, ctx.h);
    let (nx, ny) = (grid.nx, grid.ny);
    cached_denominators(ctx, scratch);
    let denom = &scratch.denominator;
    if scratch.dv_star_for != (nx, ny) {
        scratch.dv_star = Points::zeros(padded_len(nx, ny));
        scratch.dv_star_for = (nx, ny);
    }
    let w = nx + 2 * PAD;
    for r in 0..ny {
        let (row, out) = (r * nx..(r + 1) * nx, padded(nx, r, 0));
        let out = scratch.dv_star.slice_mut(out..out + nx);
        own_estimate_row(out, forces.slice(row.clone()), &denom[row], h);
    }
    for p in prescribed {
        let i = p.point as usize;
        let (r, c) = (i / nx, i % nx);
        scratch
            .dv_star
            .set(padded(nx, r, c), p.velocity - velocities.get(i));
    }
    let dv_star = &scratch.dv_star;
    let weights = neighbour_weights(ctx);
    // One region: each band sums its points' neighbour estimates, then updates v and x.
    let rows = force_band_rows(exec, nx, ny);
    scratch.neighbour_sum.resize(ny.div_ceil(rows) * rows * w);
    let mut state: Vec<((XyzMut<'_>, XyzMut<'_>), XyzMut<'_>)> = velocities
        .all_mut()
        .chunks(rows * nx)
        .into_iter()
        .zip(positions.all_mut().chunks(rows * nx))
        .zip(scratch.neighbour_sum.all_mut().chunks(rows * w))
        .collect();
    exec.each_with(&mut state, |b, ((v, x), sum)| {
        let band = Band::new(b, rows, v.x.len(), nx);
        let targets = padded(nx, band.r0, 0) - PAD..padded(nx, band.r1, 0) - PAD;
        sum_neighbour_estimates(sum, dv_star, targets, nx, &weights);
        for r in band.r0..band.r1 {
            let row = (r - band.r0) * nx..(r - band.r0 + 1) * nx;
            let all = r * nx..(r + 1) * nx;
            let s = (r - band.r0) * w + PAD;
            let sum = sum.as_ref().sub(s..s + nx);
            match external {
                None => velocity_row(v.sub(row), forces.slice(all.clone()), sum, &denom[all], h),
                Some(e) => velocity_row_split(
                    v.sub(row),
                    forces.slice(all.clone()),
                    sum,
                    &denom[all.clone()],
                    h,
                    e.slice(all),
                    h / point_mass,
                ),
            }
        }
        let all = band.r0 * nx..band.r1 * nx;
        for p in prescribed
            .iter()
            .filter(|p| all.contains(&(p.point as usize)))
        {
            let i = p.point as usize - all.start;
            (v.x[i], v.y[i], v.z[i]) = (p.velocity.x, p.velocity.y, p.velocity.z);
        }
        add_scaled(x.sub(0..all.len()), v.as_ref(), h);
    });
}

/// Zero rows and columns each side of the padded grid of [`KangScratch`].
const PAD: usize = 2;

/// Points in the padded grid.
fn padded_len(nx: usize, ny: usize) -> usize {
    (nx + 2 * PAD) * (ny + 2 * PAD)
}

/// Index of grid point `(c, r)` in the padded grid.
fn padded(nx: usize, r: usize, c: usize) -> usize {
    (r + PAD) * (nx + 2 * PAD) + c + PAD
}

/// Each point's `m + h C + h² K`, recomputed only when the mesh or a knob changed.
fn cached_denominators(ctx: &StepContext, scratch: &mut KangScratch) {
    let (grid, point_mass, h) = (ctx.grid, ctx.point_mass, ctx.h);
    let (stiffness, damping) = (ctx.stiffness(), ctx.damping());
    let n = grid.len();
    let h2 = h * h;
    let key = (
        n,
        [
            stiffness[0].to_bits(),
            stiffness[1].to_bits(),
            stiffness[2].to_bits(),
            damping.to_bits(),
            point_mass.to_bits(),
            h.to_bits(),
        ],
    );
    if scratch.denominator_key != Some(key) {
        scratch.denominator.clear();
        scratch
            .denominator
            .extend(grid.spring_counts.iter().map(|c| {
                let springs = (c[0] as f32) + (c[1] as f32) + (c[2] as f32);
                let k_sum = c[0] as f32 * stiffness[0]
                    + c[1] as f32 * stiffness[1]
                    + c[2] as f32 * stiffness[2];
                point_mass + h * damping * springs + h2 * k_sum
            }));
        scratch.denominator_key = Some(key);
    }
}

/// Each entry of [`SPRING_ORDER`]'s spring weight `h c + h² k`.
fn neighbour_weights(ctx: &StepContext) -> [f32; 12] {
    let (stiffness, damping, h) = (ctx.stiffness(), ctx.damping(), ctx.h);
    let h2 = h * h;
    SPRING_ORDER.map(|(family, _)| h * damping + h2 * stiffness[family.kind as usize])
}

simd_kernel! {
    wide
    /// `sum = Σ_k s_k · w_k` in [`SPRING_ORDER`], from zero.
    fn neighbour_sum_row(sum: XyzMut<'_>, s: [Xyz<'_>; 12], w: [f32; 12]) {
        let n = sum.x.len();
        macro_rules! axis {
            ($o:expr, $a:ident) => {{
                let o = &mut $o[..n];
                let [s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11] = s.map(|t| &t.$a[..n]);
                for i in 0..n {
                    let mut f = 0.0;
                    f += s0[i] * w[0];
                    f += s1[i] * w[1];
                    f += s2[i] * w[2];
                    f += s3[i] * w[3];
                    f += s4[i] * w[4];
                    f += s5[i] * w[5];
                    f += s6[i] * w[6];
                    f += s7[i] * w[7];
                    f += s8[i] * w[8];
                    f += s9[i] * w[9];
                    f += s10[i] * w[10];
                    f += s11[i] * w[11];
                    o[i] = f;
                }
            }};
        }
        axis!(sum.x, x);
        axis!(sum.y, y);
        axis!(sum.z, z);
    }
}

/// Into `sum`, over padded indices `targets` (the pad columns too, whose values nobody
/// reads), each point's neighbour estimates weighted by their springs' `h c + h² k`, in
/// [`SPRING_ORDER`]: a second end receives the first end's estimate, and the first the
/// second's; a neighbour outside the grid reads the padding's zero.
fn sum_neighbour_estimates(
    sum: &mut XyzMut<'_>,
    dv_star: &Points,
    targets: std::ops::Range<usize>,
    nx: usize,
    weights: &[f32; 12],
) {
    let w = (nx + 2 * PAD) as isize;
    let sources = SPRING_ORDER.map(|(family, second)| {
        let off = family.dj as isize * w + family.di;
        let shift = if second { -off } else { off };
        let start = (targets.start as isize + shift) as usize;
        dv_star.slice(start..start + targets.len())
    });
    neighbour_sum_row(sum.sub(0..targets.len()), sources, *weights);
}

/// One symplectic Euler step: `v += F h / m`, then `x += h·v`.
pub fn explicit_step(
    ctx: &StepContext,
    forces: &Points,
    prescribed: &[Prescribed],
    positions: &mut Points,
    velocities: &mut Points,
) {
    let (exec, grid, point_mass, h) = (ctx.exec, ctx.grid, ctx.point_mass, ctx.h);
    let scale = h / point_mass;
    banded_points(exec, grid.nx, grid.ny, velocities, |part, r| {
        explicit_velocity_row(part, forces.slice(r), scale)
    });
    finish_step(exec, grid, h, prescribed, positions, velocities);
}

/// Prescribed velocities win; then `x += h·v`.
fn finish_step(
    exec: &Exec,
    grid: &ClothGrid,
    h: f32,
    prescribed: &[Prescribed],
    positions: &mut Points,
    velocities: &mut Points,
) {
    for p in prescribed {
        velocities.set(p.point as usize, p.velocity);
    }
    let v = &*velocities;
    banded_points(exec, grid.nx, grid.ny, positions, |part, r| {
        add_scaled(part, v.slice(r), h)
    });
}

simd_kernel! {
    wide
    /// `v = (x − x0) / h` for the free points, so velocities match the corrected positions.
    pub fn velocity_from_positions(v: XyzMut<'_>, x: Xyz<'_>, x0: Xyz<'_>, w: &[f32], inv_h: f32) {
        let n = v.x.len();
        let w = &w[..n];
        macro_rules! axis {
            ($v:expr, $x:expr, $x0:expr) => {{
                let (v, x, x0) = (&mut $v[..n], &$x[..n], &$x0[..n]);
                for i in 0..n {
                    v[i] = if w[i] > 0.0 { (x[i] - x0[i]) * inv_h } else { v[i] };
                }
            }};
        }
        axis!(v.x, x.x, x0.x);
        axis!(v.y, x.y, x0.y);
        axis!(v.z, x.z, x0.z);
    }
}
