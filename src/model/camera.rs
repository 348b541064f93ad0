//! The orbit camera and mouse picking: pure glam math, shared by the window and headless
//! renders so both frame the scene the same way.

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles};
use serde::{Deserialize, Serialize};

/// Lowest and highest pitch, radians: never quite straight down or up.
pub const PITCH_LIMIT: f32 = 1.5;

/// A camera orbiting a target point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OrbitCamera {
    /// The point looked at, world coordinates.
    pub target: Vec3,
    /// Rotation about the vertical axis, radians; 0 looks along −z (from the +z side).
    pub yaw: f32,
    /// Elevation, radians, clamped to ±[`PITCH_LIMIT`].
    pub pitch: f32,
    /// Distance from the target, m.
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        OrbitCamera {
            target: Vec3::new(0.55, 1.75, 0.0),
            yaw: 0.5,
            pitch: 0.1,
            distance: 2.7,
            fov_y: 45f32.to_radians(),
        }
    }
}

/// A ray from the eye through a screen point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start, world coordinates.
    pub origin: Vec3,
    /// Unit direction.
    pub direction: Vec3,
}

impl Ray {
    /// The point at distance `t` along the ray.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}

impl OrbitCamera {
    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(cp * sy, sp, cp * cy) * self.distance
    }

    /// World-to-clip matrix for a viewport of `aspect` = width / height (depth 0..1).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let proj = Mat4::perspective_rh(self.fov_y, aspect.max(1e-3), 0.05, 200.0);
        proj * Mat4::look_at_rh(self.eye(), self.target, Vec3::Y)
    }

    /// Rotate by a mouse drag of `delta` pixels (right-drag).
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Move the target in the view plane by a drag of `delta` pixels on a `height`-pixel view.
    pub fn pan(&mut self, delta: Vec2, height: f32) {
        let forward = (self.target - self.eye()).normalize();
        let right = forward.cross(Vec3::Y).normalize();
        let up = right.cross(forward);
        let scale = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * delta.x + up * delta.y) * scale;
    }

    /// Zoom by `steps` wheel notches (positive zooms in).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(0.3, 60.0);
    }

    /// The ray through pixel `point` of a `size` viewport (origin top-left).
    pub fn pick_ray(&self, point: Vec2, size: Vec2) -> Ray {
        let ndc = Vec2::new(
            2.0 * point.x / size.x.max(1.0) - 1.0,
            1.0 - 2.0 * point.y / size.y.max(1.0),
        );
        let inv = self.view_proj(size.x / size.y.max(1.0)).inverse();
        let near = inv * ndc.extend(0.0).extend(1.0);
        let far = inv * ndc.extend(1.0).extend(1.0);
        let (near, far) = (near.xyz() / near.w, far.xyz() / far.w);
        Ray {
            origin: near,
            direction: (far - near).normalize(),
        }
    }

    /// Where world point `p` lands on a `size` viewport, if in front of the camera.
    pub fn project(&self, p: Vec3, size: Vec2) -> Option<Vec2> {
        let clip = self.view_proj(size.x / size.y.max(1.0)) * p.extend(1.0);
        (clip.w > 0.0).then(|| {
            let ndc = clip.xyz() / clip.w;
            Vec2::new((ndc.x + 1.0) * 0.5 * size.x, (1.0 - ndc.y) * 0.5 * size.y)
        })
    }
}

/// The nearest hit of `ray` on the triangles, as (distance, triangle index, barycentric u, v).
pub fn pick_triangle(
    ray: &Ray,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
) -> Option<(f32, usize, f32, f32)> {
    let mut best: Option<(f32, usize, f32, f32)> = None;
    for (i, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        // Möller–Trumbore, both faces.
        let (e1, e2) = (b - a, c - a);
        let p = ray.direction.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-12 {
            continue;
        }
        let inv = 1.0 / det;
        let s = ray.origin - a;
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = s.cross(e1);
        let v = ray.direction.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let dist = e2.dot(q) * inv;
        if dist > 0.0 && best.is_none_or(|b| dist < b.0) {
            best = Some((dist, i, u, v));
        }
    }
    best
}

/// Distance along `ray` to a vertical cylinder (axis from `foot` up `length`, `radius`), if hit.
pub fn pick_cylinder(ray: &Ray, foot: Vec3, length: f32, radius: f32) -> Option<f32> {
    let o = Vec2::new(ray.origin.x - foot.x, ray.origin.z - foot.z);
    let d = Vec2::new(ray.direction.x, ray.direction.z);
    let a = d.length_squared();
    if a < 1e-12 {
        return None;
    }
    let b = o.dot(d);
    let c = o.length_squared() - radius * radius;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    let t = if t > 0.0 { t } else { (-b + disc.sqrt()) / a };
    let y = ray.at(t).y;
    (t > 0.0 && y >= foot.y && y <= foot.y + length).then_some(t)
}
