//! Forces on every mass point before distribution: spring forces with damping, gravity,
//! air drag and an aerodynamic wind force per triangle.

use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::{
    simd_kernel, Band, Exec, Points, Xyz, XyzMut, FAMILIES, SPRING_ORDER,
};
use crate::sim::params::Params;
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

/// Per-band buffers of the force pass: the forces of the springs or triangles that reach
/// each band, two families at a time.
#[derive(Debug, Clone, Default)]
pub struct ForceScratch {
    bands: Vec<BandScratch>,
    springs: Vec<SpringBlock>,
}

simd_kernel! {
    wide
    /// Hooke plus damping along each spring of a row: `out = dir (k (len − rest) + c v·dir)`,
    /// from the ends' positions and velocities and the springs' `[k, rest, c]`.
    fn spring_force_row(
        ends: [Xyz<'_>; 2],
        velocities: [Xyz<'_>; 2],
        out: XyzMut<'_>,
        spring: [f32; 3],
    ) {
        let ([a, b], [va, vb], [k, rest, damping]) = (ends, velocities, spring);
        let n = out.x.len();
        let (ax, ay, az) = (&a.x[..n], &a.y[..n], &a.z[..n]);
        let (bx, by, bz) = (&b.x[..n], &b.y[..n], &b.z[..n]);
        let (avx, avy, avz) = (&va.x[..n], &va.y[..n], &va.z[..n]);
        let (bvx, bvy, bvz) = (&vb.x[..n], &vb.y[..n], &vb.z[..n]);
        let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
        for i in 0..n {
            let (dx, dy, dz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
            let len = (dx * dx + dy * dy + dz * dz).sqrt();
            let inv = 1.0 / len;
            let (ux, uy, uz) = (dx * inv, dy * inv, dz * inv);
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
    wide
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
    wide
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
    wide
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
            let inv_area = 1.0 / twice_area;
            let (nx, ny, nz) = (nx * inv_area, ny * inv_area, nz * inv_area);
            let third = 1.0 / 3.0;
            let rx = wind.x - (v0x[i] + v1x[i] + v2x[i]) * third;
            let ry = wind.y - (v0y[i] + v1y[i] + v2y[i]) * third;
            let rz = wind.z - (v0z[i] + v1z[i] + v2z[i]) * third;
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

/// Rows per band of the force pass: small enough that the band's buffers stay in cache, and
/// at least one band per thread.
pub(crate) fn force_band_rows(exec: &Exec, nx: usize, ny: usize) -> usize {
    (4096 / nx).max(8).min(ny.div_ceil(exec.threads())).max(1)
}

/// Local buffers of one band.
#[derive(Debug, Clone, Default)]
struct BandScratch {
    first: Points,
    second: Points,
}

/// Zero the entries of `buf` (at `to_local` of their global index) whose column is outside
/// `cols`, within the global `span`: the phantom springs or cells that wrap from one row's
/// end to the next.
fn zero_phantoms(
    buf: &mut Points,
    to_local: impl Fn(usize) -> usize,
    nx: usize,
    span: &std::ops::Range<usize>,
    cols: &std::ops::Range<usize>,
) {
    if span.is_empty() || (cols.start == 0 && cols.end == nx) {
        return;
    }
    for row in span.start / nx..span.end.div_ceil(nx) {
        for c in (0..cols.start).chain(cols.end..nx) {
            let p = row * nx + c;
            if span.contains(&p) {
                let l = to_local(p);
                buf.x[l] = 0.0;
                buf.y[l] = 0.0;
                buf.z[l] = 0.0;
            }
        }
    }
}

/// The spring forces of one block of rows, per family, keyed by first end: the block's key
/// rows and the two above it (zero where the grid has no spring).
#[derive(Debug, Clone, Default)]
struct SpringBlock {
    families: [Points; 6],
}

simd_kernel! {
    wide
    /// Each point's spring forces in [`SPRING_ORDER`]: `f += Σ ±s`, second ends subtracted.
    fn gather_spring_row(out: XyzMut<'_>, s: [Xyz<'_>; 12]) {
        let n = out.x.len();
        macro_rules! axis {
            ($o:expr, $a:ident) => {{
                let o = &mut $o[..n];
                let [s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11] =
                    s.map(|t| &t.$a[..n]);
                for i in 0..n {
                    let mut f = o[i];
                    f -= s0[i];
                    f += s1[i];
                    f -= s2[i];
                    f += s3[i];
                    f -= s4[i];
                    f -= s5[i];
                    f += s6[i];
                    f += s7[i];
                    f -= s8[i];
                    f += s9[i];
                    f -= s10[i];
                    f += s11[i];
                    o[i] = f;
                }
            }};
        }
        axis!(out.x, x);
        axis!(out.y, y);
        axis!(out.z, z);
    }
}

// The gather's signs follow the order: a second end (true) subtracts.
const _: () = {
    let signs = [
        true, false, true, false, true, true, false, false, true, false, true, false,
    ];
    let mut k = 0;
    while k < 12 {
        assert!(SPRING_ORDER[k].1 == signs[k]);
        k += 1;
    }
};

/// Index in [`FAMILIES`] of each entry of [`SPRING_ORDER`].
const ORDER_FAMILY: [usize; 12] = [0, 0, 1, 1, 2, 3, 3, 2, 4, 4, 5, 5];

const _: () = {
    let mut k = 0;
    while k < 12 {
        let (a, b) = (SPRING_ORDER[k].0, FAMILIES[ORDER_FAMILY[k]]);
        assert!(a.di == b.di && a.dj == b.dj);
        k += 1;
    }
};

/// Rows per block of the spring pass: few enough that the block's six families stay in
/// cache, and at least 16, so the two rows recomputed above each block stay a small share.
fn spring_block_rows(nx: usize) -> usize {
    (1024 / nx.max(1)).clamp(16, 64)
}

impl SpringBlock {
    /// The springs keyed in rows `q0 − 2 .. q1` (local row 0 is global row `q0 − 2`).
    fn compute(&mut self, ctx: &StepContext, q0: usize, q1: usize, x: &Points, v: &Points) {
        let (grid, nx, ny) = (ctx.grid, ctx.grid.nx, ctx.grid.ny);
        let (stiffness, damping) = (ctx.stiffness(), ctx.damping());
        let len = (q1 - q0 + 2) * nx;
        // Local index = global + 2 nx − q0 nx.
        let to_local = |g: usize| g + 2 * nx - q0 * nx;
        for (buf, family) in self.families.iter_mut().zip(FAMILIES) {
            buf.resize(len);
            let (cols, fam_rows) = (family.columns(nx), family.rows(ny));
            let lo = q0.saturating_sub(2).max(fam_rows.start);
            let hi = q1.min(fam_rows.end);
            let span = if lo < hi && !cols.is_empty() {
                lo * nx + cols.start..(hi - 1) * nx + cols.end
            } else {
                q0 * nx..q0 * nx
            };
            let local = to_local(span.start)..to_local(span.end);
            for a in [&mut buf.x, &mut buf.y, &mut buf.z] {
                a[..local.start].fill(0.0);
                a[local.end..].fill(0.0);
            }
            if span.is_empty() {
                continue;
            }
            let off = family.offset(nx);
            let far = span.start + off..span.end + off;
            spring_force_row(
                [x.slice(span.clone()), x.slice(far.clone())],
                [v.slice(span.clone()), v.slice(far)],
                buf.slice_mut(local),
                [
                    stiffness[family.kind as usize],
                    family.rest(grid.cell),
                    damping,
                ],
            );
            zero_phantoms(buf, to_local, nx, &span, &cols);
        }
    }

    /// The twelve sources of the block's target rows in [`SPRING_ORDER`]: a second end reads
    /// the spring keyed `offset` back, a first end its own key.
    fn sources(&self, nx: usize, targets: usize) -> [Xyz<'_>; 12] {
        std::array::from_fn(|k| {
            let (family, second) = SPRING_ORDER[k];
            let start = 2 * nx - if second { family.offset(nx) } else { 0 };
            self.families[ORDER_FAMILY[k]].slice(start..start + targets)
        })
    }
}

/// Spring forces (Hooke's law plus damping along the spring) added into `forces`.
///
/// The grid is cut into bands of rows and each band into blocks small enough for the cache.
/// A block computes each family's springs that reach it (recomputing the two rows above),
/// then each point gathers its springs' forces in the reference's order in one pass, so bands
/// are independent (one parallel region) and the sums agree bit for bit with
/// [`crate::sim::reference::add_spring_forces`].
pub fn add_spring_forces(
    ctx: &StepContext,
    positions: &Points,
    velocities: &Points,
    forces: &mut Points,
    scratch: &mut ForceScratch,
) {
    let (exec, grid) = (ctx.exec, ctx.grid);
    let (nx, ny) = (grid.nx, grid.ny);
    let rows = force_band_rows(exec, nx, ny);
    let block = spring_block_rows(nx);
    scratch
        .springs
        .resize_with(ny.div_ceil(rows), SpringBlock::default);
    exec.any_band_with(
        forces.all_mut(),
        rows * nx,
        &mut scratch.springs,
        |b, mut part, s| {
            let band = Band::new(b, rows, part.x.len(), nx);
            for q0 in (band.r0..band.r1).step_by(block) {
                let q1 = (q0 + block).min(band.r1);
                s.compute(ctx, q0, q1, positions, velocities);
                let local = (q0 - band.r0) * nx..(q1 - band.r0) * nx;
                gather_spring_row(part.sub(local), s.sources(nx, (q1 - q0) * nx));
            }
            false
        },
    );
}

/// Gravity, air drag and wind on the free points (`weights[i] > 0`), added into `forces`.
///
/// The aerodynamic force of a triangle is `aero · area · |v_rel| ((v_rel · n) n + c_t v_t)`:
/// quadratic drag (`aero` = ½ρC) on the normal part plus a little skin friction on the
/// tangential part (`c_t` = [`SKIN_FRICTION`], so wind along the flag streams it out), shared
/// by its three corners. The per-point coefficient is capped at `m/h`, so one step cannot
/// reverse the relative air speed, which would go unstable for very light cloth. Banded like
/// [`add_spring_forces`]; agrees bit for bit with [`crate::sim::reference::add_external_forces`].
pub fn add_external_forces(
    ctx: &StepContext,
    wind: Vec3,
    positions: &Points,
    velocities: &Points,
    forces: &mut Points,
    scratch: &mut ForceScratch,
) {
    let (exec, grid, params, h) = (ctx.exec, ctx.grid, ctx.params, ctx.h);
    let (point_mass, weights) = (ctx.point_mass, ctx.weights);
    let (nx, ny) = (grid.nx, grid.ny);
    let weight = -params.gravity * point_mass;
    let drag = params.air_drag * point_mass;
    let cap = point_mass / h;
    let rows = force_band_rows(exec, nx, ny);
    scratch
        .bands
        .resize_with(ny.div_ceil(rows), BandScratch::default);
    // Cell (i, j) has corners a = (i, j), b = (i + 1, j), c = (i, j + 1), d = (i + 1, j + 1)
    // and the triangles (a, c, b) and (b, c, d).
    let (cells, cell_rows) = (0..nx - 1, 0..ny - 1);
    exec.any_band_with(
        forces.all_mut(),
        rows * nx,
        &mut scratch.bands,
        |b, mut part, s| {
            let band = Band::new(b, rows, part.x.len(), nx);
            let all = band.r0 * nx..band.r1 * nx;
            gravity_drag_row(
                part.sub(0..all.len()),
                velocities.slice(all.clone()),
                &weights[all],
                weight,
                drag,
            );
            if params.aero == 0.0 {
                return false;
            }
            s.first.resize((band.r1 - band.base) * nx);
            s.second.resize((band.r1 - band.base) * nx);
            let lo = band.r0.saturating_sub(1);
            let span = band.span(&(lo..band.r1.min(cell_rows.end).max(lo)), &cells);
            if !span.is_empty() {
                for (second, buf) in [(false, &mut s.first), (true, &mut s.second)] {
                    let a = span.clone();
                    let b = a.start + 1..a.end + 1;
                    let c = a.start + nx..a.end + nx;
                    let d = a.start + nx + 1..a.end + nx + 1;
                    let corners = if second { [b, c, d] } else { [a, c, b] };
                    let t = TriangleRow {
                        p: corners.clone().map(|r| positions.slice(r)),
                        v: corners.map(|r| velocities.slice(r)),
                    };
                    triangle_force_row(t, buf.slice_mut(band.local(&span)), wind, params.aero, cap);
                    zero_phantoms(buf, |p| band.local(&(p..p)).start, nx, &span, &cells);
                }
            }
            gather_triangle_forces(&band, &mut part, s, weights, &cells, &cell_rows);
            false
        },
    );
}

/// Each point receives its triangles in the reference's order (cells row by row, the first
/// triangle before the second): the cell up-left's second triangle (as d), the cell above
/// (as c), the cell to the left (as b), then its own cell's first (as a). Each entry is
/// (second triangle, di, dj).
const TRIANGLE_ORDER: [(bool, usize, usize); 6] = [
    (true, 1, 1),
    (false, 0, 1),
    (true, 0, 1),
    (false, 1, 0),
    (true, 1, 0),
    (false, 0, 0),
];

/// Add the band's triangle forces (computed into `s`) onto its free points, in
/// [`TRIANGLE_ORDER`].
fn gather_triangle_forces(
    band: &Band,
    part: &mut XyzMut<'_>,
    s: &BandScratch,
    weights: &[f32],
    cells: &std::ops::Range<usize>,
    cell_rows: &std::ops::Range<usize>,
) {
    let nx = band.nx;
    for (second, di, dj) in TRIANGLE_ORDER {
        let keys = band.span(&band.keys(cell_rows, dj), cells);
        if keys.is_empty() {
            continue;
        }
        let off = dj * nx + di;
        let buf = if second { &s.second } else { &s.first };
        let targets = keys.start + off..keys.end + off;
        add_row_free(
            part.sub(band.target(&keys, off)),
            buf.slice(band.local(&keys)),
            &weights[targets],
        );
    }
}

simd_kernel! {
    wide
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
