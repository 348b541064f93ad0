//! Points as structure-of-arrays, and windows of them that kernels read and write.
use super::*;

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
    /// [`Points::get`] is not always inlined there.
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
    pub(super) fn within_kernel(p: Xyz<'_>, limit2: f32) -> bool {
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
    pub(super) fn finite_kernel(p: Xyz<'_>) -> bool {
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
