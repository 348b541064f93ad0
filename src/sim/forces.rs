//! Forces on every mass point before distribution: spring forces with damping, gravity,
//! air drag and an aerodynamic wind force per triangle.

use super::cloth::{ClothGrid, SpringKind};
use super::lanes::{
    banded_points, shifted_span, simd_kernel, Exec, Family, Points, Shift, Xyz, XyzMut,
    ANTI_DIAGONAL, BEND_HORIZONTAL, BEND_VERTICAL, DIAGONAL, HORIZONTAL, VERTICAL,
};
use super::params::Params;
use glam::Vec3;

/// The wind's velocity at time `t` seconds: the mean wind plus deterministic gusts.
///
/// Gusts are a fixed sum of sines whose phases come from `wind_seed`, so a scenario replays
/// bit for bit.
pub fn wind_at(params: &Params, t: f32) -> Vec3 {
    if params.wind_speed == 0.0 {
        return Vec3::ZERO;
    }
    let mut state = params.wind_seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut phase = || {
        // splitmix64: a tiny, well-mixed generator so phases depend only on the seed.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 24) as f32 * std::f32::consts::TAU
    };
    let gust_freqs = [0.31f32, 0.73, 1.37, 2.9];
    let mut speed_var = 0.0;
    let mut dir_var = 0.0;
    for (n, f) in gust_freqs.iter().enumerate() {
        let w = 1.0 / (n + 1) as f32;
        speed_var += w * (f * std::f32::consts::TAU * t + phase()).sin();
        dir_var += w * (0.7 * f * std::f32::consts::TAU * t + phase()).sin();
    }
    // Normalise so the variation stays within ±gust of the mean speed.
    let norm: f32 = (1..=gust_freqs.len()).map(|n| 1.0 / n as f32).sum();
    let speed = params.wind_speed * (1.0 + params.wind_gust * speed_var / norm).max(0.0);
    let heading = params.wind_direction.to_radians() + params.wind_gust * 0.5 * dir_var / norm;
    Vec3::new(heading.cos(), 0.0, -heading.sin()) * speed
}

/// Tangential (skin-friction) share of the aerodynamic force, relative to the normal one.
pub const SKIN_FRICTION: f32 = 0.1;

/// Per-spring and per-triangle forces of two families at a time, keyed by first end or cell.
#[derive(Debug, Clone, Default)]
pub struct ForceScratch {
    first: Points,
    second: Points,
}

/// The order in which each point receives its springs' forces: the same order as the
/// reference's spring list (rows, columns, shear by cell, bend rows, bend columns), so the
/// sums agree bit for bit. `true` marks the second end (the force is subtracted).
const SPRING_PASSES: [&[(Family, bool)]; 4] = [
    &[(HORIZONTAL, true), (HORIZONTAL, false)],
    &[(VERTICAL, true), (VERTICAL, false)],
    &[
        (DIAGONAL, true),
        (ANTI_DIAGONAL, true),
        (ANTI_DIAGONAL, false),
        (DIAGONAL, false),
    ],
    &[
        (BEND_HORIZONTAL, true),
        (BEND_HORIZONTAL, false),
        (BEND_VERTICAL, true),
        (BEND_VERTICAL, false),
    ],
];

simd_kernel! {
    /// Hooke plus damping along each spring of a row: `out = dir (k (len − rest) + c v·dir)`.
    fn spring_force_row(
        a: Xyz<'_>,
        b: Xyz<'_>,
        va: Xyz<'_>,
        vb: Xyz<'_>,
        out: XyzMut<'_>,
        k: f32,
        rest: f32,
        damping: f32,
    ) {
        let n = out.x.len();
        let (ax, ay, az) = (&a.x[..n], &a.y[..n], &a.z[..n]);
        let (bx, by, bz) = (&b.x[..n], &b.y[..n], &b.z[..n]);
        let (avx, avy, avz) = (&va.x[..n], &va.y[..n], &va.z[..n]);
        let (bvx, bvy, bvz) = (&vb.x[..n], &vb.y[..n], &vb.z[..n]);
        let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len = (dx * dx + dy * dy + dz * dz).sqrt();
            let (ux, uy, uz) = (dx / len, dy / len, dz / len);
            let rel = (bvx[i] - avx[i]) * ux + (bvy[i] - avy[i]) * uy + (bvz[i] - avz[i]) * uz;
            let s = k * (len - rest) + damping * rel;
            // The reference skips springs with len <= ε (a NaN length is not skipped).
            let ok = len > f32::EPSILON || len.is_nan();
            ox[i] = if ok { ux * s } else { 0.0 };
            oy[i] = if ok { uy * s } else { 0.0 };
            oz[i] = if ok { uz * s } else { 0.0 };
        }
    }
}

simd_kernel! {
    /// `dst += src`.
    pub(crate) fn add_row(dst: XyzMut<'_>, src: Xyz<'_>) {
        let n = dst.x.len();
        let (sx, sy, sz) = (&src.x[..n], &src.y[..n], &src.z[..n]);
        let (dx, dy, dz) = (&mut dst.x[..n], &mut dst.y[..n], &mut dst.z[..n]);
        for i in 0..n {
            dx[i] += sx[i];
            dy[i] += sy[i];
            dz[i] += sz[i];
        }
    }
}

simd_kernel! {
    /// `dst -= src`.
    pub(crate) fn sub_row(dst: XyzMut<'_>, src: Xyz<'_>) {
        let n = dst.x.len();
        let (sx, sy, sz) = (&src.x[..n], &src.y[..n], &src.z[..n]);
        let (dx, dy, dz) = (&mut dst.x[..n], &mut dst.y[..n], &mut dst.z[..n]);
        for i in 0..n {
            dx[i] -= sx[i];
            dy[i] -= sy[i];
            dz[i] -= sz[i];
        }
    }
}

simd_kernel! {
    /// `dst += src` where the point is free (`w > 0`).
    fn add_row_free(dst: XyzMut<'_>, src: Xyz<'_>, w: &[f32]) {
        let n = dst.x.len();
        let (sx, sy, sz, w) = (&src.x[..n], &src.y[..n], &src.z[..n], &w[..n]);
        let (dx, dy, dz) = (&mut dst.x[..n], &mut dst.y[..n], &mut dst.z[..n]);
        for i in 0..n {
            let free = w[i] > 0.0;
            dx[i] = if free { dx[i] + sx[i] } else { dx[i] };
            dy[i] = if free { dy[i] + sy[i] } else { dy[i] };
            dz[i] = if free { dz[i] + sz[i] } else { dz[i] };
        }
    }
}

simd_kernel! {
    /// Gravity and linear drag on the free points of a band.
    fn gravity_drag_row(f: XyzMut<'_>, v: Xyz<'_>, w: &[f32], weight: f32, drag: f32) {
        let n = f.x.len();
        let (vx, vy, vz, w) = (&v.x[..n], &v.y[..n], &v.z[..n], &w[..n]);
        let (fx, fy, fz) = (&mut f.x[..n], &mut f.y[..n], &mut f.z[..n]);
        for i in 0..n {
            let free = w[i] > 0.0;
            fx[i] = if free { fx[i] + (0.0 - drag * vx[i]) } else { fx[i] };
            fy[i] = if free { fy[i] + (weight - drag * vy[i]) } else { fy[i] };
            fz[i] = if free { fz[i] + (0.0 - drag * vz[i]) } else { fz[i] };
        }
    }
}

/// The wind's force on one triangle per cell of a row, corners `p0, p1, p2`.
struct TriangleRow<'a> {
    p: [Xyz<'a>; 3],
    v: [Xyz<'a>; 3],
}

simd_kernel! {
    /// Quadratic drag with skin friction on each triangle of a row, capped at `cap` per corner.
    fn triangle_force_row(t: TriangleRow<'_>, out: XyzMut<'_>, wind: Vec3, aero: f32, cap: f32) {
        let n = out.x.len();
        let [p0, p1, p2] = t.p;
        let [v0, v1, v2] = t.v;
        let (p0x, p0y, p0z) = (&p0.x[..n], &p0.y[..n], &p0.z[..n]);
        let (p1x, p1y, p1z) = (&p1.x[..n], &p1.y[..n], &p1.z[..n]);
        let (p2x, p2y, p2z) = (&p2.x[..n], &p2.y[..n], &p2.z[..n]);
        let (v0x, v0y, v0z) = (&v0.x[..n], &v0.y[..n], &v0.z[..n]);
        let (v1x, v1y, v1z) = (&v1.x[..n], &v1.y[..n], &v1.z[..n]);
        let (v2x, v2y, v2z) = (&v2.x[..n], &v2.y[..n], &v2.z[..n]);
        let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
        for i in 0..n {
            let (ex, ey, ez) = (p1x[i] - p0x[i], p1y[i] - p0y[i], p1z[i] - p0z[i]);
            let (gx, gy, gz) = (p2x[i] - p0x[i], p2y[i] - p0y[i], p2z[i] - p0z[i]);
            let (nx, ny, nz) = (ey * gz - gy * ez, ez * gx - gz * ex, ex * gy - gx * ey);
            let twice_area = (nx * nx + ny * ny + nz * nz).sqrt();
            let (nx, ny, nz) = (nx / twice_area, ny / twice_area, nz / twice_area);
            let rx = wind.x - (v0x[i] + v1x[i] + v2x[i]) / 3.0;
            let ry = wind.y - (v0y[i] + v1y[i] + v2y[i]) / 3.0;
            let rz = wind.z - (v0z[i] + v1z[i] + v2z[i]) / 3.0;
            let speed = (rx * rx + ry * ry + rz * rz).sqrt();
            let coeff = (aero * twice_area / 6.0 * speed).min(cap);
            let rn = rx * nx + ry * ny + rz * nz;
            let (mx, my, mz) = (nx * rn, ny * rn, nz * rn);
            let fx = (mx + (rx - mx) * SKIN_FRICTION) * coeff;
            let fy = (my + (ry - my) * SKIN_FRICTION) * coeff;
            let fz = (mz + (rz - mz) * SKIN_FRICTION) * coeff;
            let ok = twice_area > f32::EPSILON || twice_area.is_nan();
            ox[i] = if ok { fx } else { 0.0 };
            oy[i] = if ok { fy } else { 0.0 };
            oz[i] = if ok { fz } else { 0.0 };
        }
    }
}

fn stiffness_of(kind: SpringKind, stiffness: [f32; 3]) -> f32 {
    stiffness[kind as usize]
}

/// Fill `out` with the force of every spring of `family`, keyed by its first end, over the
/// keys' contiguous span; the phantom springs across the rows' ends are set to zero.
#[allow(clippy::too_many_arguments)]
fn family_forces(
    exec: &Exec,
    grid: &ClothGrid,
    family: Family,
    k: f32,
    damping: f32,
    x: &Points,
    v: &Points,
    out: &mut Points,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    let keys = Shift::first_end(family, nx, ny).key_span(nx);
    let off = family.offset(nx);
    let rest = family.rest(grid.cell);
    let cols = family.columns(nx);
    banded_points(exec, nx, ny, out, |mut part, range| {
        let lo = range.start.max(keys.start);
        let hi = range.end.min(keys.end);
        if lo >= hi {
            return;
        }
        let local = lo - range.start..hi - range.start;
        spring_force_row(
            x.slice(lo..hi),
            x.slice(lo + off..hi + off),
            v.slice(lo..hi),
            v.slice(lo + off..hi + off),
            part.sub(local),
            k,
            rest,
            damping,
        );
        zero_phantoms(&mut part, range.start, lo..hi, nx, &cols);
    });
}

/// Zero the entries of `part` (which starts at index `first`) inside `span` whose column is
/// not in `cols`: the phantom springs or cells that wrap from one row's end to the next.
fn zero_phantoms(
    part: &mut XyzMut<'_>,
    first: usize,
    span: std::ops::Range<usize>,
    nx: usize,
    cols: &std::ops::Range<usize>,
) {
    if cols.start == 0 && cols.end == nx {
        return;
    }
    for row in span.start / nx..span.end.div_ceil(nx) {
        for c in (0..cols.start).chain(cols.end..nx) {
            let p = row * nx + c;
            if span.contains(&p) {
                let i = p - first;
                part.x[i] = 0.0;
                part.y[i] = 0.0;
                part.z[i] = 0.0;
            }
        }
    }
}

/// Add a per-key force field into `f` at the targets of `shift`.
fn scatter(
    exec: &Exec,
    grid: &ClothGrid,
    f: &mut Points,
    src: &Points,
    shift: &Shift,
    op: Scatter<'_>,
) {
    shifted_span(exec, grid.nx, grid.ny, f, shift, |dst, keys| match op {
        Scatter::Add => add_row(dst, src.slice(keys)),
        Scatter::Sub => sub_row(dst, src.slice(keys)),
        Scatter::AddFree(w) => {
            let lo = (keys.start as isize + shift.di + (shift.dj * grid.nx) as isize) as usize;
            add_row_free(dst, src.slice(keys.clone()), &w[lo..lo + keys.len()])
        }
    });
}

/// How [`scatter`] combines.
#[derive(Clone, Copy)]
enum Scatter<'a> {
    Add,
    Sub,
    /// Add only where the target's weight is positive.
    AddFree(&'a [f32]),
}

/// Spring forces (Hooke's law plus damping along the spring) added into `forces`, family by
/// family. Agrees bit for bit with [`super::reference::add_spring_forces`].
#[allow(clippy::too_many_arguments)]
pub fn add_spring_forces(
    exec: &Exec,
    grid: &ClothGrid,
    stiffness: [f32; 3],
    damping: f32,
    positions: &Points,
    velocities: &Points,
    forces: &mut Points,
    scratch: &mut ForceScratch,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    let n = grid.len();
    scratch.first.resize(n);
    scratch.second.resize(n);
    for group in SPRING_PASSES {
        // At most two families per group, so two buffers hold their forces.
        let mut families: Vec<Family> = Vec::with_capacity(2);
        for &(fam, _) in group {
            if !families.contains(&fam) {
                families.push(fam);
            }
        }
        for (slot, &fam) in families.iter().enumerate() {
            let out = if slot == 0 {
                &mut scratch.first
            } else {
                &mut scratch.second
            };
            let k = stiffness_of(fam.kind, stiffness);
            family_forces(exec, grid, fam, k, damping, positions, velocities, out);
        }
        for &(fam, second) in group {
            let src = if fam == families[0] {
                &scratch.first
            } else {
                &scratch.second
            };
            if second {
                scatter(
                    exec,
                    grid,
                    forces,
                    src,
                    &Shift::second_end(fam, nx, ny),
                    Scatter::Sub,
                );
            } else {
                scatter(
                    exec,
                    grid,
                    forces,
                    src,
                    &Shift::first_end(fam, nx, ny),
                    Scatter::Add,
                );
            }
        }
    }
}

/// Gravity, air drag and wind on the free points (`weights[i] > 0`), added into `forces`.
///
/// The aerodynamic force of a triangle is `aero · area · |v_rel| ((v_rel · n) n + c_t v_t)`:
/// quadratic drag (`aero` = ½ρC) on the normal part plus a little skin friction on the
/// tangential part (`c_t` = [`SKIN_FRICTION`], so wind along the flag streams it out), shared
/// by its three corners. The per-point coefficient is capped at `m/h`, so one step cannot
/// reverse the relative air speed, which would go unstable for very light cloth. Agrees bit
/// for bit with [`super::reference::add_external_forces`].
#[allow(clippy::too_many_arguments)]
pub fn add_external_forces(
    exec: &Exec,
    grid: &ClothGrid,
    params: &Params,
    wind: Vec3,
    h: f32,
    point_mass: f32,
    weights: &[f32],
    positions: &Points,
    velocities: &Points,
    forces: &mut Points,
    scratch: &mut ForceScratch,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    let weight = -params.gravity * point_mass;
    let drag = params.air_drag * point_mass;
    banded_points(exec, nx, ny, forces, |part, range| {
        gravity_drag_row(
            part,
            velocities.slice(range.clone()),
            &weights[range],
            weight,
            drag,
        )
    });
    if params.aero == 0.0 {
        return;
    }
    let cap = point_mass / h;
    let n = grid.len();
    scratch.first.resize(n);
    scratch.second.resize(n);
    // Cell (i, j) has corners a = (i, j), b = (i + 1, j), c = (i, j + 1), d = (i + 1, j + 1)
    // and the triangles (a, c, b) and (b, c, d).
    let cells = nx - 1;
    for (second, out) in [(false, &mut scratch.first), (true, &mut scratch.second)] {
        let span = 0..(ny - 2) * nx + cells;
        banded_points(exec, nx, ny, out, |mut part, range| {
            let lo = range.start.max(span.start);
            let hi = range.end.min(span.end);
            if lo >= hi {
                return;
            }
            let a = lo..hi;
            let b = lo + 1..hi + 1;
            let c = lo + nx..hi + nx;
            let d = lo + nx + 1..hi + nx + 1;
            let corners = if second { [b, c, d] } else { [a, c, b] };
            let t = TriangleRow {
                p: corners.clone().map(|r| positions.slice(r)),
                v: corners.map(|r| velocities.slice(r)),
            };
            let local = lo - range.start..hi - range.start;
            triangle_force_row(t, part.sub(local), wind, params.aero, cap);
            zero_phantoms(&mut part, range.start, lo..hi, nx, &(0..cells));
        });
    }
    // Each point receives its triangles in the reference's order (cells row by row, the
    // first triangle before the second): the cell up-left's second triangle (as d), the cell
    // above (as c), the cell to the left (as b), then its own cell's first triangle (as a).
    let order: [(bool, isize, usize); 6] = [
        (true, 1, 1),
        (false, 0, 1),
        (true, 0, 1),
        (false, 1, 0),
        (true, 1, 0),
        (false, 0, 0),
    ];
    for (second, di, dj) in order {
        let src = if second {
            &scratch.second
        } else {
            &scratch.first
        };
        let shift = Shift {
            cols: 0..cells,
            rows: 0..ny - 1,
            di,
            dj,
        };
        scatter(exec, grid, forces, src, &shift, Scatter::AddFree(weights));
    }
}

simd_kernel! {
    /// `dst += src · s`.
    pub(crate) fn add_scaled(dst: XyzMut<'_>, src: Xyz<'_>, s: f32) {
        let n = dst.x.len();
        let (sx, sy, sz) = (&src.x[..n], &src.y[..n], &src.z[..n]);
        let (dx, dy, dz) = (&mut dst.x[..n], &mut dst.y[..n], &mut dst.z[..n]);
        for i in 0..n {
            dx[i] += sx[i] * s;
            dy[i] += sy[i] * s;
            dz[i] += sz[i] * s;
        }
    }
}
