//! The data-parallel layout the fast kernels share: points as structure-of-arrays, the grid's
//! spring families as constant index offsets, runtime SIMD dispatch and fixed row bands for
//! threads.
//!
//! Every kernel computes each element from inputs no other element of the same loop writes,
//! so the result is the same bit for bit whatever the SIMD width, the band split or the number
//! of threads.

use crate::sim::mesh::cloth::SpringKind;
use glam::Vec3;
use std::ops::Range;
use std::sync::Arc;

/// The SIMD copies a kernel has, best last: the one place the processor's features are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// The baseline target's instructions only (SSE2 on x86_64).
    Portable,
    /// AVX2 (eight lanes).
    Avx2,
    /// AVX-512F (sixteen lanes), for the kernels marked `wide`.
    Avx512,
}

static PORTABLE_ONLY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Run every kernel's portable copy even where the processor has more: for testing the path
/// other processors take. Global to the process.
pub fn use_portable_kernels(on: bool) {
    PORTABLE_ONLY.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// The best SIMD level this processor runs, or [`SimdLevel::Portable`] when forced.
#[inline]
pub fn simd_level() -> SimdLevel {
    if PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed) {
        return SimdLevel::Portable;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return SimdLevel::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return SimdLevel::Avx2;
        }
    }
    SimdLevel::Portable
}

/// Define a kernel once and compile it for the baseline target and for AVX2, chosen at run
/// time by [`simd_level`]. The body must be branch-free straight-line loops for the AVX2 copy
/// to pay. No FMA is enabled, so every copy rounds identically. A kernel marked `wide` gets
/// an AVX-512 copy too, for the loops that measured faster with sixteen lanes.
macro_rules! simd_kernel {
    (wide $(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::sim::kernels::lanes::{simd_level, SimdLevel};
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                match simd_level() {
                    // SAFETY: the processor supports AVX-512F, as `simd_level` read.
                    SimdLevel::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: the processor supports AVX2, as `simd_level` read.
                    SimdLevel::Avx2 => return unsafe { avx2($($arg),*) },
                    SimdLevel::Portable => {}
                }
            }
            body($($arg),*)
        }
    };
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::sim::kernels::lanes::{simd_level, SimdLevel};
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                if simd_level() >= SimdLevel::Avx2 {
                    // SAFETY: the processor supports AVX2 (AVX-512F implies it), as
                    // `simd_level` read.
                    return unsafe { avx2($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}
pub(crate) use simd_kernel;

/// Points as three parallel arrays of coordinates, so vector loops read them without gathers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Points {
    /// x coordinates.
    pub x: Vec<f32>,
    /// y coordinates.
    pub y: Vec<f32>,
    /// z coordinates.
    pub z: Vec<f32>,
}

/// A read-only window of [`Points`] (the same index range of each coordinate array).
#[derive(Debug, Clone, Copy)]
pub struct Xyz<'a> {
    /// x coordinates.
    pub x: &'a [f32],
    /// y coordinates.
    pub y: &'a [f32],
    /// z coordinates.
    pub z: &'a [f32],
}

/// A writable window of [`Points`].
#[derive(Debug)]
pub struct XyzMut<'a> {
    /// x coordinates.
    pub x: &'a mut [f32],
    /// y coordinates.
    pub y: &'a mut [f32],
    /// z coordinates.
    pub z: &'a mut [f32],
}

impl Points {
    /// `n` points at the origin.
    pub fn zeros(n: usize) -> Points {
        Points {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Copy `from` into these arrays, resizing them.
    pub fn load(&mut self, from: &[Vec3]) {
        self.resize(from.len());
        for (i, p) in from.iter().enumerate() {
            self.x[i] = p.x;
            self.y[i] = p.y;
            self.z[i] = p.z;
        }
    }

    /// Write these points into `to` (which must have the same length).
    pub fn store(&self, to: &mut [Vec3]) {
        for (i, p) in to.iter_mut().enumerate() {
            *p = Vec3::new(self.x[i], self.y[i], self.z[i]);
        }
    }

    /// The points as a `Vec3` vector.
    pub fn to_vec3(&self) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO; self.len()];
        self.store(&mut out);
        out
    }

    /// Resize to `n` points (new ones at the origin).
    pub fn resize(&mut self, n: usize) {
        self.x.resize(n, 0.0);
        self.y.resize(n, 0.0);
        self.z.resize(n, 0.0);
    }

    /// Copy another set of points of any length into this one.
    pub fn copy_from(&mut self, other: &Points) {
        self.x.clone_from(&other.x);
        self.y.clone_from(&other.y);
        self.z.clone_from(&other.z);
    }

    /// Add `other`, point by point (the shorter length of the two).
    pub fn add(&mut self, other: &Points) {
        for (a, b) in [
            (&mut self.x, &other.x),
            (&mut self.y, &other.y),
            (&mut self.z, &other.z),
        ] {
            for (p, q) in a.iter_mut().zip(b) {
                *p += q;
            }
        }
    }

    /// Set every coordinate to zero.
    pub fn fill_zero(&mut self) {
        self.x.fill(0.0);
        self.y.fill(0.0);
        self.z.fill(0.0);
    }

    /// Point `i`.
    #[inline]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// The points `k`, for the contacts' hot loops: written out, since `[_; N]::map` over
    /// [`Points::get`] is not always inlined there (5 % of still air's frame with both
    /// contact stages went to the call).
    #[inline(always)]
    pub fn get_n<const N: usize>(&self, k: [usize; N]) -> [Vec3; N] {
        let mut out = [Vec3::ZERO; N];
        for (o, &i) in out.iter_mut().zip(&k) {
            *o = self.get(i);
        }
        out
    }

    /// Set point `i`.
    #[inline]
    pub fn set(&mut self, i: usize, p: Vec3) {
        self.x[i] = p.x;
        self.y[i] = p.y;
        self.z[i] = p.z;
    }

    /// Points `r` for reading.
    #[inline]
    pub fn slice(&self, r: Range<usize>) -> Xyz<'_> {
        let all = Xyz {
            x: &self.x,
            y: &self.y,
            z: &self.z,
        };
        all.sub(r)
    }

    /// Points `r` for writing.
    #[inline]
    pub fn slice_mut(&mut self, r: Range<usize>) -> XyzMut<'_> {
        self.all_mut().into_sub(r)
    }

    /// All points for writing.
    #[inline]
    pub fn all_mut(&mut self) -> XyzMut<'_> {
        XyzMut {
            x: &mut self.x,
            y: &mut self.y,
            z: &mut self.z,
        }
    }
}

impl<'a> XyzMut<'a> {
    /// The same points, read-only.
    #[inline]
    pub fn as_ref(&self) -> Xyz<'_> {
        Xyz {
            x: self.x,
            y: self.y,
            z: self.z,
        }
    }

    /// A narrower window, for writing.
    #[inline]
    pub fn sub(&mut self, r: Range<usize>) -> XyzMut<'_> {
        let reborrowed = XyzMut {
            x: &mut *self.x,
            y: &mut *self.y,
            z: &mut *self.z,
        };
        reborrowed.into_sub(r)
    }

    /// The window `r` of these points, consuming the borrow.
    #[inline]
    pub fn into_sub(self, r: Range<usize>) -> XyzMut<'a> {
        XyzMut {
            x: &mut self.x[r.clone()],
            y: &mut self.y[r.clone()],
            z: &mut self.z[r],
        }
    }

    /// Split into `[0, mid)` and `[mid, len)`.
    #[inline]
    pub fn split_at(self, mid: usize) -> (XyzMut<'a>, XyzMut<'a>) {
        let (x0, x1) = self.x.split_at_mut(mid);
        let (y0, y1) = self.y.split_at_mut(mid);
        let (z0, z1) = self.z.split_at_mut(mid);
        (
            XyzMut {
                x: x0,
                y: y0,
                z: z0,
            },
            XyzMut {
                x: x1,
                y: y1,
                z: z1,
            },
        )
    }

    /// Cut into consecutive windows of `chunk` points (the last may be shorter).
    pub fn chunks(self, chunk: usize) -> Vec<XyzMut<'a>> {
        self.x
            .chunks_mut(chunk)
            .zip(self.y.chunks_mut(chunk))
            .zip(self.z.chunks_mut(chunk))
            .map(|((x, y), z)| XyzMut { x, y, z })
            .collect()
    }
}

impl<'a> Xyz<'a> {
    /// A narrower window.
    #[inline]
    pub fn sub(&self, r: Range<usize>) -> Xyz<'a> {
        Xyz {
            x: &self.x[r.clone()],
            y: &self.y[r.clone()],
            z: &self.z[r],
        }
    }
}

simd_kernel! {
    /// True when every point is finite and closer to the origin than `limit`.
    fn within_kernel(p: Xyz<'_>, limit2: f32) -> bool {
        let n = p.x.len();
        let (x, y, z) = (&p.x[..n], &p.y[..n], &p.z[..n]);
        let mut ok = true;
        for i in 0..n {
            // A NaN or an infinity fails the comparison.
            ok &= x[i] * x[i] + y[i] * y[i] + z[i] * z[i] < limit2;
        }
        ok
    }
}

simd_kernel! {
    /// True when every coordinate is finite.
    fn finite_kernel(p: Xyz<'_>) -> bool {
        let n = p.x.len();
        let (x, y, z) = (&p.x[..n], &p.y[..n], &p.z[..n]);
        let mut ok = true;
        for i in 0..n {
            // Infinity times zero and NaN times zero are NaN, which is not equal to zero.
            ok &= x[i] * 0.0 == 0.0 && y[i] * 0.0 == 0.0 && z[i] * 0.0 == 0.0;
        }
        ok
    }
}

/// True when every point is finite and less than `limit` from the origin.
pub fn all_within(points: &Points, limit: f32) -> bool {
    within_kernel(points.slice(0..points.len()), limit * limit)
}

/// True when every coordinate of every point is finite.
pub fn all_finite(points: &Points) -> bool {
    finite_kernel(points.slice(0..points.len()))
}

/// One family of springs on the regular grid: each joins point `(i, j)` to `(i + di, j + dj)`.
/// Springs are keyed by their first end `a`; the second end is `a + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Family {
    /// Column step from the first end to the second.
    pub di: isize,
    /// Row step from the first end to the second.
    pub dj: usize,
    /// Which stiffness the family uses.
    pub kind: SpringKind,
}

/// Structural springs along rows, (i, j)–(i + 1, j).
pub const HORIZONTAL: Family = Family {
    di: 1,
    dj: 0,
    kind: SpringKind::Structural,
};
/// Structural springs along columns, (i, j)–(i, j + 1).
pub const VERTICAL: Family = Family {
    di: 0,
    dj: 1,
    kind: SpringKind::Structural,
};
/// Shear springs on the falling diagonal, (i, j)–(i + 1, j + 1).
pub const DIAGONAL: Family = Family {
    di: 1,
    dj: 1,
    kind: SpringKind::Shear,
};
/// Shear springs on the rising diagonal, (i + 1, j)–(i, j + 1).
pub const ANTI_DIAGONAL: Family = Family {
    di: -1,
    dj: 1,
    kind: SpringKind::Shear,
};
/// Bend springs along rows, (i, j)–(i + 2, j).
pub const BEND_HORIZONTAL: Family = Family {
    di: 2,
    dj: 0,
    kind: SpringKind::Bend,
};
/// Bend springs along columns, (i, j)–(i, j + 2).
pub const BEND_VERTICAL: Family = Family {
    di: 0,
    dj: 2,
    kind: SpringKind::Bend,
};

impl Family {
    /// The index step from a spring's first end to its second on a grid `nx` wide.
    #[inline]
    pub fn offset(self, nx: usize) -> usize {
        ((self.dj * nx) as isize + self.di) as usize
    }

    /// Columns of the first ends.
    #[inline]
    pub fn columns(self, nx: usize) -> Range<usize> {
        let lo = (-self.di).max(0) as usize;
        let hi = nx.saturating_sub(self.di.max(0) as usize);
        lo..hi.max(lo)
    }

    /// Rows of the first ends.
    #[inline]
    pub fn rows(self, ny: usize) -> Range<usize> {
        0..ny.saturating_sub(self.dj)
    }

    /// Rest length on a grid of square cells `cell` wide.
    pub fn rest(self, cell: f32) -> f32 {
        let (di, dj) = (self.di.unsigned_abs() as f32, self.dj as f32);
        if di != 0.0 && dj != 0.0 {
            cell * std::f32::consts::SQRT_2
        } else {
            cell * (di + dj)
        }
    }

    /// Number of springs in this family on an `nx × ny` grid.
    pub fn count(self, nx: usize, ny: usize) -> usize {
        self.columns(nx).len() * self.rows(ny).len()
    }
}

/// Every spring family, in the order the reference's spring list stores them.
pub const FAMILIES: [Family; 6] = [
    HORIZONTAL,
    VERTICAL,
    DIAGONAL,
    ANTI_DIAGONAL,
    BEND_HORIZONTAL,
    BEND_VERTICAL,
];

/// The order in which each point receives its springs' contributions, the same as the
/// reference's spring list (rows, columns, shear by cell, bend rows, bend columns), so sums
/// agree bit for bit. `true` marks the second end of the family's springs.
pub const SPRING_ORDER: [(Family, bool); 12] = [
    (HORIZONTAL, true),
    (HORIZONTAL, false),
    (VERTICAL, true),
    (VERTICAL, false),
    (DIAGONAL, true),
    (ANTI_DIAGONAL, true),
    (ANTI_DIAGONAL, false),
    (DIAGONAL, false),
    (BEND_HORIZONTAL, true),
    (BEND_HORIZONTAL, false),
    (BEND_VERTICAL, true),
    (BEND_VERTICAL, false),
];

/// Springs of all kinds on an `nx × ny` grid.
pub fn spring_count(nx: usize, ny: usize) -> usize {
    FAMILIES.iter().map(|f| f.count(nx, ny)).sum()
}

/// Structural and shear springs (those the constraint pass visits) on an `nx × ny` grid.
pub fn constrained_count(nx: usize, ny: usize) -> usize {
    FAMILIES[..4].iter().map(|f| f.count(nx, ny)).sum()
}

/// Target rows `[r0, r1)` of one band of a pass over spring families, and `base`, the first
/// row of its local buffers (two rows above `r0`, for the springs and cells reaching in).
#[derive(Debug, Clone, Copy)]
pub struct Band {
    /// First target row.
    pub r0: usize,
    /// One past the last target row.
    pub r1: usize,
    /// First row of the band's local buffers.
    pub base: usize,
    /// Grid width.
    pub nx: usize,
}

impl Band {
    /// Band `b` of bands `rows` high, whose part of the array has `len` points.
    pub fn new(b: usize, rows: usize, len: usize, nx: usize) -> Band {
        let r0 = b * rows;
        Band {
            r0,
            r1: r0 + len / nx,
            base: r0.saturating_sub(2),
            nx,
        }
    }

    /// Keys (first ends or cells) in `rows` whose targets, `dj` rows below, lie in the band.
    pub fn keys(&self, rows: &Range<usize>, dj: usize) -> Range<usize> {
        let lo = self.r0.saturating_sub(dj).max(rows.start);
        let hi = self.r1.saturating_sub(dj).min(rows.end);
        lo..hi.max(lo)
    }

    /// The contiguous index span of key rows `rows` and columns `cols` (row ends between).
    pub fn span(&self, rows: &Range<usize>, cols: &Range<usize>) -> Range<usize> {
        if rows.is_empty() || cols.is_empty() {
            return 0..0;
        }
        rows.start * self.nx + cols.start..(rows.end - 1) * self.nx + cols.end
    }

    /// A global index range in the local buffers.
    pub fn local(&self, r: &Range<usize>) -> Range<usize> {
        r.start - self.base * self.nx..r.end - self.base * self.nx
    }

    /// A global index range in the band's part of the force array.
    pub fn target(&self, r: &Range<usize>, off: usize) -> Range<usize> {
        r.start + off - self.r0 * self.nx..r.end + off - self.r0 * self.nx
    }
}

/// What bands report and the executor combines: a flag (`bool`) or a set of them (`u8`), or'd.
pub trait Flags: Copy + Default + Send + std::ops::BitOr<Output = Self> {}
impl<T: Copy + Default + Send + std::ops::BitOr<Output = T>> Flags for T {}

/// How a stage spreads its rows over threads. Bands are fixed by the mesh and the thread
/// count alone, and every element is computed the same way in any band, so results do not
/// depend on scheduling.
#[derive(Debug, Clone, Default)]
pub struct Exec {
    pool: Option<Arc<rayon::ThreadPool>>,
}

/// Meshes with fewer points than this stay on one thread when `threads` is automatic: below
/// it a thread hand-off costs more than the work it shares.
pub const AUTO_THREADS_MIN_POINTS: usize = 256 * 256;

impl Exec {
    /// One thread: every band runs in order on the caller's thread.
    pub fn serial() -> Exec {
        Exec { pool: None }
    }

    /// The executor for `threads` (0 = automatic) on a mesh of `points` points.
    pub fn for_mesh(threads: u32, points: usize) -> Exec {
        let n = match threads {
            0 if points < AUTO_THREADS_MIN_POINTS => 1,
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n as usize,
        };
        if n <= 1 {
            return Exec::serial();
        }
        match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
            Ok(pool) => Exec {
                pool: Some(Arc::new(pool)),
            },
            Err(e) => {
                log::warn!("could not start {n} solver threads ({e}); using one");
                Exec::serial()
            }
        }
    }

    /// Run `f` on one of the pool's threads (or here without a pool), so that the bands of
    /// every stage inside it are handed out by a worker that is already awake: entering the
    /// pool once per frame instead of once per stage saves a wake-up per stage.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            None => f(),
            Some(pool) => pool.install(f),
        }
    }

    /// Threads this executor uses.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Run `f(band, window)` on consecutive windows of `chunk` points of `data`, in parallel
    /// when there is a pool, else in order; true if any call returned true.
    pub fn any_band<T: Flags>(
        &self,
        data: XyzMut<'_>,
        chunk: usize,
        f: impl Fn(usize, XyzMut<'_>) -> T + Sync + Send,
    ) -> T {
        match &self.pool {
            None if chunk >= data.x.len() => f(0, data),
            None => data
                .chunks(chunk)
                .into_iter()
                .enumerate()
                .fold(T::default(), |acc, (b, c)| f(b, c) | acc),
            Some(pool) => {
                use rayon::prelude::*;
                let chunks = data.chunks(chunk);
                pool.install(|| {
                    chunks
                        .into_par_iter()
                        .enumerate()
                        .map(|(b, c)| f(b, c))
                        .reduce(T::default, |a, b| a | b)
                })
            }
        }
    }

    /// [`Exec::any_band`] with one scratch value per band (`scratch` must have a value for
    /// every band).
    pub fn any_band_with<S: Send, T: Flags>(
        &self,
        data: XyzMut<'_>,
        chunk: usize,
        scratch: &mut [S],
        f: impl Fn(usize, XyzMut<'_>, &mut S) -> T + Sync + Send,
    ) -> T {
        let chunks = data.chunks(chunk.max(1));
        match &self.pool {
            None => chunks
                .into_iter()
                .zip(scratch.iter_mut())
                .enumerate()
                .fold(T::default(), |acc, (b, (c, s))| f(b, c, s) | acc),
            Some(pool) => {
                use rayon::prelude::*;
                pool.install(|| {
                    chunks
                        .into_par_iter()
                        .zip(scratch.par_iter_mut())
                        .enumerate()
                        .map(|(b, (c, s))| f(b, c, s))
                        .reduce(T::default, |a, b| a | b)
                })
            }
        }
    }

    /// Run `f(band, state)` on each band's own state (already cut into bands), in parallel
    /// when there is a pool, else in order.
    pub fn each_with<S: Send>(&self, states: &mut [S], f: impl Fn(usize, &mut S) + Sync + Send) {
        match &self.pool {
            None => states.iter_mut().enumerate().for_each(|(b, s)| f(b, s)),
            Some(pool) => {
                use rayon::prelude::*;
                pool.install(|| states.par_iter_mut().enumerate().for_each(|(b, s)| f(b, s)))
            }
        }
    }

    /// [`Exec::any_band`] for work that returns nothing.
    pub fn each_band(
        &self,
        data: XyzMut<'_>,
        chunk: usize,
        f: impl Fn(usize, XyzMut<'_>) + Sync + Send,
    ) {
        self.any_band(data, chunk, |b, c| {
            f(b, c);
            false
        });
    }

    /// Rows per band for a grid `ny` rows high: one band without a pool, else a few per
    /// thread. Always even, so bands start on even rows (which the constraint colours need).
    pub fn band_rows(&self, ny: usize) -> usize {
        match &self.pool {
            None => ny.max(2).next_multiple_of(2),
            Some(pool) => {
                let bands = pool.current_num_threads() * 4;
                ny.div_ceil(bands).max(2).next_multiple_of(2)
            }
        }
    }
}

/// Run `kernel(points_part, index_range)` over consecutive bands of whole rows.
pub fn banded_points(
    exec: &Exec,
    nx: usize,
    ny: usize,
    points: &mut Points,
    kernel: impl Fn(XyzMut<'_>, Range<usize>) + Sync + Send,
) {
    let chunk = exec.band_rows(ny) * nx;
    exec.each_band(points.all_mut(), chunk, |b, part| {
        let start = b * chunk;
        let end = start + part.x.len();
        kernel(part, start..end);
    });
}
