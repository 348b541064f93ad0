//! Fixed row bands over threads, so results do not depend on the thread count.
use super::*;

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
    pub(super) pool: Option<Arc<rayon::ThreadPool>>,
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
