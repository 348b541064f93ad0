//! The time integrators: Kang et al.'s approximate implicit step (paper eq. 1–4) and
//! symplectic Euler as the explicit baseline.

use super::cloth::ClothGrid;
use super::context::StepContext;
use super::forces::add_scaled;
use super::forces::force_band_rows;
use super::lanes::{banded_points, simd_kernel, Band, Exec, Points, Xyz, XyzMut, SPRING_ORDER};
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
    dv_star: Points,
    neighbour_sum: Points,
    denominator: Vec<f32>,
    denominator_key: Option<(usize, [u32; 6])>,
    /// Per family, 1 for the keys of real springs and 0 for the phantoms across the rows'
    /// ends, for the grid `masks_for`.
    masks: Vec<Vec<f32>>,
    masks_for: (usize, usize),
}

simd_kernel! {
    /// `dst += src · w` where `mask > 0`.
    fn add_scaled_masked(dst: XyzMut<'_>, src: Xyz<'_>, mask: &[f32], w: f32) {
        let n = dst.x.len();
        let mask = &mask[..n];
        macro_rules! axis {
            ($d:expr, $s:expr) => {{
                let (d, s) = (&mut $d[..n], &$s[..n]);
                for i in 0..n {
                    d[i] = if mask[i] > 0.0 { d[i] + s[i] * w } else { d[i] };
                }
            }};
        }
        axis!(dst.x, src.x);
        axis!(dst.y, src.y);
        axis!(dst.z, src.z);
    }
}

simd_kernel! {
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
/// bit with [`super::reference::kang_step`].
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
    let n = grid.len();
    cached_denominators(ctx, scratch);
    cached_masks(nx, ny, scratch);
    let denom = &scratch.denominator;
    scratch.dv_star.resize(n);
    banded_points(exec, nx, ny, &mut scratch.dv_star, |part, r| {
        own_estimate_row(part, forces.slice(r.clone()), &denom[r], h)
    });
    for p in prescribed {
        let i = p.point as usize;
        scratch.dv_star.set(i, p.velocity - velocities.get(i));
    }
    scratch.neighbour_sum.resize(n);
    let (dv_star, masks) = (&scratch.dv_star, &scratch.masks);
    // One region: each band sums its points' neighbour estimates, then updates v and x.
    let rows = force_band_rows(exec, nx, ny);
    let mut state: Vec<(XyzMut<'_>, XyzMut<'_>)> = velocities
        .all_mut()
        .chunks(rows * nx)
        .into_iter()
        .zip(positions.all_mut().chunks(rows * nx))
        .collect();
    exec.any_band_with(
        scratch.neighbour_sum.all_mut(),
        rows * nx,
        &mut state,
        |b, mut sum, (v, x)| {
            let band = Band::new(b, rows, sum.x.len(), nx);
            sum_neighbour_estimates(ctx, &band, &mut sum, dv_star, masks);
            let all = band.r0 * nx..band.r1 * nx;
            match external {
                None => velocity_row(
                    v.sub(0..all.len()),
                    forces.slice(all.clone()),
                    sum.as_ref(),
                    &denom[all.clone()],
                    h,
                ),
                Some(e) => velocity_row_split(
                    v.sub(0..all.len()),
                    forces.slice(all.clone()),
                    sum.as_ref(),
                    &denom[all.clone()],
                    h,
                    e.slice(all.clone()),
                    h / point_mass,
                ),
            }
            for p in prescribed
                .iter()
                .filter(|p| all.contains(&(p.point as usize)))
            {
                let i = p.point as usize - all.start;
                (v.x[i], v.y[i], v.z[i]) = (p.velocity.x, p.velocity.y, p.velocity.z);
            }
            add_scaled(x.sub(0..all.len()), v.as_ref(), h);
            false
        },
    );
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

/// Per spring family, 1 on the columns where its springs start, for the masked kernels.
fn cached_masks(nx: usize, ny: usize, scratch: &mut KangScratch) {
    let n = nx * ny;
    if scratch.masks_for != (nx, ny) || scratch.masks.len() != SPRING_ORDER.len() {
        scratch.masks = SPRING_ORDER
            .iter()
            .map(|&(family, _)| {
                let cols = family.columns(nx);
                (0..n)
                    .map(|k| if cols.contains(&(k % nx)) { 1.0 } else { 0.0 })
                    .collect()
            })
            .collect();
        scratch.masks_for = (nx, ny);
    }
}

/// Into `sum`, each of the band's points' neighbour estimates weighted by their springs'
/// `h c + h² k`.
fn sum_neighbour_estimates(
    ctx: &StepContext,
    band: &Band,
    sum: &mut XyzMut<'_>,
    dv_star: &Points,
    masks: &[Vec<f32>],
) {
    let (nx, ny, h) = (ctx.grid.nx, ctx.grid.ny, ctx.h);
    let (stiffness, damping) = (ctx.stiffness(), ctx.damping());
    let h2 = h * h;
    sum.x.fill(0.0);
    sum.y.fill(0.0);
    sum.z.fill(0.0);
    for (pass, &(family, second)) in SPRING_ORDER.iter().enumerate() {
        let w = h * damping + h2 * stiffness[family.kind as usize];
        let off = family.offset(nx);
        let (cols, fam_rows) = (family.columns(nx), family.rows(ny));
        // The second end receives the first end's estimate, and the first the second's.
        let (dj, target_off, source_off) = if second {
            (family.dj, off, 0)
        } else {
            (0, 0, off)
        };
        let keys = band.span(&band.keys(&fam_rows, dj), &cols);
        if keys.is_empty() {
            continue;
        }
        let dst = sum.sub(band.target(&keys, target_off));
        let src = dv_star.slice(keys.start + source_off..keys.end + source_off);
        if family.di == 0 {
            add_scaled(dst, src, w);
        } else {
            add_scaled_masked(dst, src, &masks[pass][keys], w);
        }
    }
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
