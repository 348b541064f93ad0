//! Tuning aid: run the quality benchmark's three scenes for one parameter set.
//!
//! `cargo run --release --example tune -- method=paper substeps=20 k=5`

use drape::bench::quality::{run_scene, Scene};
use drape::sim::Params;

fn main() {
    let mut p = Params {
        threads: 1,
        ..Params::default()
    };
    for a in std::env::args().skip(1) {
        let (n, v) = a.split_once('=').expect("name=value");
        if let Err(e) = p.set(n, v) {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
    let mut line = String::new();
    for scene in Scene::ALL {
        let r = run_scene(&p, scene).expect("valid");
        line += &format!(
            "{}: {:.3} ms it {:.0} over {:5.2}% max {:.3} zz {:.3}{} | ",
            scene.name(),
            r.ms_per_frame,
            r.iterations_mean,
            r.superelastic_fraction * 100.0,
            r.max_strain,
            r.zigzag,
            if scene == Scene::Fall {
                format!(" fall {:.2}", r.fall_ratio)
            } else {
                String::new()
            }
        );
        if r.recoveries > 0 {
            line += &format!("REC {} ", r.recoveries);
        }
    }
    println!("{line}");
    if std::env::var("STAGES").is_ok() {
        stages(&p);
    }
}

/// Stage times per sub-step, µs, over 60 hanging frames.
#[allow(dead_code)]
pub fn stages(p: &drape::sim::Params) {
    let mut sim = drape::sim::Simulation::new(p.clone()).unwrap();
    sim.set_stage_timing(true);
    let mut t = drape::sim::StageTimes::default();
    for _ in 0..30 {
        sim.step(&Default::default());
    }
    for _ in 0..60 {
        t.add(&sim.step(&Default::default()).times);
    }
    let n = 60.0 * p.substeps as f64 / 1e6;
    println!(
        "per substep µs: forces {:.1} distr {:.1} integ {:.1} constr {:.1} smooth {:.1} contacts {:.1}",
        t.forces / n, t.distribution / n, t.integration / n, t.constraints / n, t.smoothing / n, t.contacts / n
    );
}
