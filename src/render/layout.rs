//! Where the scene's fixed parts sit and how they look: the sun, the pole, its finial, the
//! markers of S and the shadow's plane, named in one place.

use crate::sim::PoleCapsule;
use crate::sim::POLE_LENGTH;
use glam::{Mat4, Vec3, Vec4};

/// Direction toward the sun.
pub fn light_direction() -> Vec3 {
    Vec3::new(0.45, 0.85, 0.35).normalize()
}

/// The pole's wood.
pub const POLE_COLOUR: [f32; 4] = [0.55, 0.42, 0.30, 1.0];
/// The gilt ball on top of the pole.
pub const FINIAL_COLOUR: [f32; 4] = [0.93, 0.76, 0.25, 1.0];
/// The markers of the points S tied to the pole.
pub const MARKER_COLOUR: [f32; 4] = [0.95, 0.45, 0.10, 1.0];
/// The finial's diameter, in pole radii.
pub const FINIAL_SIZE: f32 = 2.4;
/// How far the finial's centre sits above the pole's top, in pole radii.
pub const FINIAL_LIFT: f32 = 1.6;
/// A marker's diameter, in pole radii.
pub const MARKER_SIZE: f32 = 1.9;
/// How far below the ground's height the ground is drawn, m: cloth lying on the ground
/// stays in front of it (at the same depth the huge ground quad would win pixels).
pub const GROUND_DRAWN_BELOW: f32 = 0.002;
/// How far below the ground's height the shadow is drawn, m: between the drawn ground and
/// cloth lying on it, so the flag's shadow never covers the flag.
pub const SHADOW_BELOW: f32 = 0.001;
/// Segments around the pole's cylinder.
pub const CYLINDER_SEGMENTS: u32 = 24;
/// Segments of the finial's and markers' spheres.
pub const SPHERE_SEGMENTS: u32 = 12;

/// The pole's cylinder and its finial: each a model matrix (of the unit mesh) and a colour.
pub fn pole_parts(capsule: &PoleCapsule) -> [(Mat4, [f32; 4]); 2] {
    let r = capsule.radius;
    [
        (
            Mat4::from_translation(capsule.foot) * Mat4::from_scale(Vec3::new(r, POLE_LENGTH, r)),
            POLE_COLOUR,
        ),
        (
            Mat4::from_translation(capsule.foot + Vec3::Y * (POLE_LENGTH + r * FINIAL_LIFT))
                * Mat4::from_scale(Vec3::splat(r * FINIAL_SIZE)),
            FINIAL_COLOUR,
        ),
    ]
}

/// A marker of S at `position`, for a pole of `radius`.
pub fn marker(position: Vec3, radius: f32) -> (Mat4, [f32; 4]) {
    (
        Mat4::from_translation(position) * Mat4::from_scale(Vec3::splat(radius * MARKER_SIZE)),
        MARKER_COLOUR,
    )
}

/// Projects world points along the light onto the ground at `ground_height` (drawn just
/// below it, over the drawn ground).
pub fn shadow_projection(ground_height: f32) -> Mat4 {
    let l = light_direction();
    let h = ground_height - SHADOW_BELOW;
    Mat4::from_cols(
        Vec4::X,
        Vec4::new(-l.x / l.y, 0.0, -l.z / l.y, 0.0),
        Vec4::Z,
        Vec4::new(l.x / l.y * h, h, l.z / l.y * h, 1.0),
    )
}
