//! Closest points between the primitives the bounds and the response measure: a point and a
//! triangle, two segments, and a box and a box.

use glam::Vec3;

/// The part of a triangle a point is closest to: what the response keys its pushes by, so
/// two triangles sharing an edge do not both push a point off that edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Feature {
    /// The triangle's interior.
    Face,
    /// The edge between corners `i` and `(i + 1) % 3`.
    Edge(u8),
    /// Corner `i`.
    Corner(u8),
}

/// The point of triangle `abc` nearest `p`, as barycentric weights of `a`, `b`, `c`, and the
/// feature it lies on (Ericson, Real-Time Collision Detection, 5.1.5).
pub(crate) fn point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> ([f32; 3], Feature) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ([1.0, 0.0, 0.0], Feature::Corner(0));
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return ([0.0, 1.0, 0.0], Feature::Corner(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return ([1.0 - v, v, 0.0], Feature::Edge(0));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return ([0.0, 0.0, 1.0], Feature::Corner(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return ([1.0 - w, 0.0, w], Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return ([0.0, 1.0 - w, w], Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    ([1.0 - v - w, v, w], Feature::Face)
}

/// The squared distance from `p` to triangle `abc`.
pub(crate) fn point_triangle_distance2(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let ([u, v, w], _) = point_triangle(p, a, b, c);
    (p - (a * u + b * v + c * w)).length_squared()
}

/// The parameters `(s, t)` of the nearest points `p0 + s (p1 − p0)` and `q0 + t (q1 − q0)`
/// of two segments (Ericson 5.1.9); parallel segments get one of their nearest pairs.
pub(crate) fn segment_segment(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> (f32, f32) {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    const TINY: f32 = 1.0e-20;
    if a <= TINY && e <= TINY {
        return (0.0, 0.0);
    }
    if a <= TINY {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= TINY {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1.0e-12 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// The squared distance between segments `p0 p1` and `q0 q1`.
pub(crate) fn segment_segment_distance2(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> f32 {
    let (s, t) = segment_segment(p0, p1, q0, q1);
    (p0.lerp(p1, s) - q0.lerp(q1, t)).length_squared()
}

/// The squared distance between boxes `(lo, hi)` (0 when they overlap).
#[inline]
pub(crate) fn box_distance2(a: (Vec3, Vec3), b: (Vec3, Vec3)) -> f32 {
    let gap = (a.0 - b.1).max(b.0 - a.1).max(Vec3::ZERO);
    gap.length_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest point by brute force over a fine barycentric grid.
    fn brute_point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
        let n = 200;
        let mut best = f32::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                let q = a + (b - a) * u + (c - a) * v;
                best = best.min((p - q).length_squared());
            }
        }
        best.sqrt()
    }

    fn brute_segments(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> f32 {
        let n = 400;
        let mut best = f32::INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
                best = best.min((p0.lerp(p1, s) - q0.lerp(q1, t)).length_squared());
            }
        }
        best.sqrt()
    }

    /// A fixed pseudo-random sequence in [-1, 1].
    fn noise(k: u32) -> f32 {
        let h = (k.wrapping_mul(0x9E37_79B9) ^ 0x5bd1_e995).wrapping_mul(0x85eb_ca6b);
        (h >> 8) as f32 / (1u32 << 23) as f32 - 1.0
    }

    fn random_point(k: u32) -> Vec3 {
        Vec3::new(noise(3 * k), noise(3 * k + 1), noise(3 * k + 2))
    }

    #[test]
    fn point_triangle_matches_brute_force() {
        for k in 0..60 {
            let [p, a, b, c] = [0, 1, 2, 3].map(|i| random_point(4 * k + i));
            let exact = point_triangle_distance2(p, a, b, c).sqrt();
            let brute = brute_point_triangle(p, a, b, c);
            assert!(exact <= brute + 1e-5, "case {k}: {exact} > {brute}");
            assert!(brute - exact < 0.02, "case {k}: {exact} far below {brute}");
        }
    }

    #[test]
    fn segment_segment_matches_brute_force() {
        for k in 0..60 {
            let [p0, p1, q0, q1] = [0, 1, 2, 3].map(|i| random_point(4 * k + 1000 + i));
            let exact = segment_segment_distance2(p0, p1, q0, q1).sqrt();
            let brute = brute_segments(p0, p1, q0, q1);
            assert!(exact <= brute + 1e-5, "case {k}: {exact} > {brute}");
            assert!(brute - exact < 0.01, "case {k}: {exact} far below {brute}");
        }
        // Parallel segments side by side.
        let d = segment_segment_distance2(Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Y + Vec3::X);
        assert!((d - 1.0).abs() < 1e-6);
    }

    #[test]
    fn features_name_the_nearest_part() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert_eq!(
            point_triangle(Vec3::new(0.2, 0.2, 1.0), a, b, c).1,
            Feature::Face
        );
        assert_eq!(
            point_triangle(Vec3::new(0.5, -1.0, 0.0), a, b, c).1,
            Feature::Edge(0)
        );
        assert_eq!(
            point_triangle(Vec3::new(-1.0, -1.0, 0.0), a, b, c).1,
            Feature::Corner(0)
        );
        assert_eq!(
            point_triangle(Vec3::new(1.0, 1.0, 0.0), a, b, c).1,
            Feature::Edge(1)
        );
    }
}
