//! Compare: two flags driven by one input. The same settings give the same flag bit for
//! bit, other settings another; the left flag is the one it would be alone; a grab on
//! either half pulls the same grid point on both.

use drape::model::compare::{map_point, parse_settings, CompareError, Side};
use drape::model::viewer::{Button, InputEvent, Viewer};
use drape::sim::{Params, Simulation};
use glam::{Vec2, Vec3};
use std::process::Command;

mod common;
use common::press;

fn viewer(compare: Option<&str>) -> Viewer {
    let mut v = Viewer::new(Params::default()).unwrap();
    v.viewport = Vec2::new(1200.0, 600.0);
    v.set_compare(compare).unwrap();
    v
}

/// A pole drag on the left half, then a grab on `grab_right` half's flag; the left flag's
/// positions after every step, and the point grabbed.
fn drive(v: &mut Viewer, grab_right: bool) -> (Vec<Vec<Vec3>>, u32) {
    let mut left = Vec::new();
    let half = v.scene_viewport();
    let foot = v.sim.pole_capsule().foot;
    let start = v.camera.project(foot + Vec3::Y * 0.6, half).unwrap();
    press(v, start);
    for k in 0..20 {
        v.handle(InputEvent::Move {
            pos: start + Vec2::new(6.0 * k as f32, -2.0 * k as f32),
        });
        v.step_now();
        left.push(v.sim.positions().to_vec());
    }
    v.handle(InputEvent::Release {
        button: Button::Left,
    });
    let (c, r) = (v.sim.grid().nx * 3 / 4, v.sim.grid().ny / 2);
    let at = match &v.compare {
        Some(side) if grab_right => {
            let p = side.sim.positions()[side.sim.grid().index(c, r)];
            v.camera.project(p, half).unwrap() + Vec2::new(half.x, 0.0)
        }
        _ => {
            let p = v.sim.positions()[v.sim.grid().index(c, r)];
            v.camera.project(p, half).unwrap()
        }
    };
    press(v, at);
    let grabbed = v.grabbed_point().expect("the press grabbed a cloth point");
    for k in 0..15 {
        v.handle(InputEvent::Move {
            pos: at + Vec2::new(-8.0 * k as f32, 5.0 * k as f32),
        });
        v.step_now();
        left.push(v.sim.positions().to_vec());
    }
    (left, grabbed)
}

#[test]
fn the_same_settings_give_the_same_flag_and_other_settings_another() {
    let mut same = viewer(Some("method=drape"));
    let (left, grabbed) = drive(&mut same, true);
    let right = same.compare.as_ref().unwrap();
    assert_eq!(right.sim.positions(), same.sim.positions(), "bit for bit");
    assert!(
        right.sim.pole().offset.length() > 0.05,
        "one drag moved both poles"
    );
    assert_eq!(right.sim.pole().offset, same.sim.pole().offset);
    let (c, r) = (grabbed as usize % 50, grabbed as usize / 50);
    assert!(
        c > 30 && r > 15 && r < 35,
        "the grab on the right half took ({c}, {r})"
    );

    // The left flag is the one it would be without a comparison.
    let mut alone = viewer(None);
    let (alone_left, _) = drive(&mut alone, false);
    assert!(alone_left == left, "Compare leaves the left flag as it is");

    let mut other = viewer(Some("method=paper"));
    let (paper_left, _) = drive(&mut other, false);
    assert!(
        paper_left == left,
        "the left flag does not depend on the right"
    );
    let right = other.compare.as_ref().unwrap();
    assert_eq!(
        right.sim.params().substeps,
        1,
        "the right flag runs the paper's method"
    );
    let gap = right
        .sim
        .positions()
        .iter()
        .zip(other.sim.positions())
        .map(|(a, b)| a.distance(*b))
        .fold(0.0f32, f32::max);
    assert!(
        gap > 0.01,
        "the paper's flag hangs otherwise: {gap} m apart at most"
    );
}

#[test]
fn parameter_changes_and_resets_reach_both_flags() {
    let mut v = viewer(Some("alpha=0.2"));
    let mut p = v.sim.params().clone();
    p.set("wind_speed", "11").unwrap();
    v.set_params(p).unwrap();
    v.step_now();
    let right = v.compare.as_ref().unwrap();
    assert_eq!(
        right.sim.params().wind_speed,
        11.0,
        "the wind blows on both"
    );
    assert_eq!(
        right.sim.params().alpha,
        0.2,
        "the right keeps its own setting"
    );
    v.release();
    v.step_now();
    assert!(v.compare.as_ref().unwrap().sim.released());
    v.reset();
    let right = v.compare.as_ref().unwrap();
    assert!(!right.sim.released() && right.sim.frame() == 0);
    assert!(matches!(
        v.set_compare(Some("alpha=7")),
        Err(CompareError::Param { .. })
    ));
    assert!(v.compare.is_some(), "a refused setting changes nothing");
}

#[test]
fn grabs_map_to_the_same_grid_place_on_another_mesh() {
    let a = Simulation::new(Params::default()).unwrap();
    let mut p = Params::default();
    p.set("nx", "26").unwrap();
    p.set("ny", "11").unwrap();
    let b = Simulation::new(p).unwrap();
    let (ga, gb) = (a.grid(), b.grid());
    assert_eq!(map_point(ga, ga, 1234), 1234);
    assert_eq!(
        map_point(ga, gb, ga.index(49, 49) as u32),
        gb.index(25, 10) as u32
    );
    assert_eq!(map_point(ga, gb, ga.index(0, 0) as u32), 0);
    assert_eq!(
        map_point(ga, gb, ga.index(24, 25) as u32),
        gb.index(12, 5) as u32
    );
    let side = Side::new(&Params::default(), "nx=26, ny=11").unwrap();
    assert_eq!(side.sim.grid().nx, 26);
    assert_eq!(
        parse_settings(" method=paper , alpha=1 ").unwrap(),
        [
            ("method".to_string(), "paper".to_string()),
            ("alpha".to_string(), "1".to_string())
        ]
    );
    let e = parse_settings("method=paper,stiffness=2")
        .unwrap_err()
        .to_string();
    assert!(e.contains("stiffness") && e.contains("valid names"), "{e}");
}

fn drape(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .env("RUST_LOG", "off")
        .output()
        .unwrap()
}

/// `drape run --compare` rows: (side, the row without its solver time).
fn rows(compare: &str) -> Vec<(String, String)> {
    let o = drape(&[
        "run",
        "--frames",
        "6",
        "--set",
        "nx=16",
        "--set",
        "ny=12",
        "--scenario",
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/wave.ron"),
        "--compare",
        compare,
        "--metrics",
        "-",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("side,frame,time_s,solver_ms,"));
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let rest: Vec<&str> = cells[1..3].iter().chain(&cells[4..]).copied().collect();
            (cells[0].to_string(), rest.join(","))
        })
        .collect()
}

#[test]
fn the_command_line_writes_both_sides_and_refuses_bad_settings() {
    let same = rows("method=drape");
    assert_eq!(same.len(), 12, "a left and a right row a frame");
    for pair in same.chunks(2) {
        assert_eq!((pair[0].0.as_str(), pair[1].0.as_str()), ("left", "right"));
        assert_eq!(pair[0].1, pair[1].1, "the same settings, the same row");
    }
    let other = rows("method=paper,alpha=1");
    assert!(other.chunks(2).any(|p| p[0].1 != p[1].1), "paper differs");
    for (a, b) in same.iter().zip(&other).step_by(2) {
        assert_eq!(a, b, "the left flag is the same whatever the right runs");
    }

    let dir = std::env::temp_dir().join(format!("drape-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Two flags side by side: with the same settings the halves show the same flag (below
    // the status lines, which name the settings), with the paper's method another.
    let pair = |compare: &str| {
        let out = dir.join("pair.png");
        let o = drape(&[
            "render",
            "--scenario",
            concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/wave.ron"),
            "--frames",
            "20",
            "--width",
            "321",
            "--height",
            "180",
            "--compare",
            compare,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        image::open(&out).unwrap().to_rgba8()
    };
    let differing = |image: &image::RgbaImage| {
        assert_eq!(image.dimensions(), (321, 180));
        let half = 160;
        // Each half is 160 pixels; the line between them covers the columns 159 and 160.
        (1..half - 1)
            .flat_map(|x| (70..180).map(move |y| (x, y)))
            .filter(|&(x, y)| image.get_pixel(x, y) != image.get_pixel(x + half, y))
            .count()
    };
    assert_eq!(differing(&pair("method=drape")), 0, "the same flag twice");
    assert!(
        differing(&pair("method=paper")) > 200,
        "the paper's flag hangs elsewhere"
    );
    let run = |compare: &'static str| {
        vec![
            "run",
            "--frames",
            "2",
            "--metrics",
            "-",
            "--compare",
            compare,
        ]
    };
    for args in [
        run("stiffness=2"),
        run("alpha"),
        vec![
            "render",
            "--out",
            "x.png",
            "--compare",
            "method=paper,mass=0",
        ],
    ] {
        let o = drape(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("error:") && err.lines().count() == 1,
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
