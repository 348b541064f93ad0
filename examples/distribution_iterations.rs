//! What force distribution saves the constraint pass, in follow and force mode, with and
//! without gravity and air: the README's measurement (`cargo run --release --example
//! distribution_iterations`).

use drape::bench::distribution_iterations;
use drape::sim::PoleDrive;
use glam::Vec3;

fn main() {
    let follow = |f: usize| {
        PoleDrive::Follow(Vec3::new(
            0.0,
            0.0,
            if (f / 5) % 2 == 0 { 0.6 } else { -0.6 },
        ))
    };
    let force =
        |f: usize| PoleDrive::Force(Vec3::Z * if (f / 5) % 2 == 0 { 0.024 } else { -0.024 });
    for gravity in [0.0, 9.81] {
        for aero in [0.0, 0.6] {
            let (w, wo) = (
                distribution_iterations(true, aero, gravity, follow),
                distribution_iterations(false, aero, gravity, follow),
            );
            println!(
                "follow mode, gravity {gravity}, aero {aero}: with distribution {w}, without {wo}"
            );
            let (w, wo) = (
                distribution_iterations(true, aero, gravity, force),
                distribution_iterations(false, aero, gravity, force),
            );
            println!(
                "force mode, gravity {gravity}, aero {aero}: with distribution {w}, without {wo}"
            );
        }
    }
}
