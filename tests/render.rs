//! Screenshot tests on whatever adapter wgpu finds (lavapipe in CI): goldens compared with a
//! perceptual tolerance, and checks that need no golden.

use drape::model::scenario::{Player, Scenario};
use drape::model::{FrameOptions, OrbitCamera, SceneView, ViewMode};
use drape::render::compare::compare;
use drape::render::headless::{default_flag, Headless};
use drape::sim::{Params, Simulation};
use glam::Vec2;
use std::path::PathBuf;

const W: u32 = 320;
const H: u32 = 240;

fn headless() -> Headless {
    match Headless::new(W, H, &default_flag()) {
        Ok(h) => h,
        // Never skip silently: a machine without an adapter fails with the install hint.
        Err(e) => panic!("{e}"),
    }
}

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/scenarios/{name}.ron"))
}

/// Play scenario `name` for `frames` frames (its own count when `None`).
fn play(name: &str, frames: Option<u32>) -> (Simulation, OrbitCamera) {
    play_with(name, frames, &[])
}

/// [`play`] with parameters `sets` on top of the scenario's own.
fn play_with(name: &str, frames: Option<u32>, sets: &[(&str, &str)]) -> (Simulation, OrbitCamera) {
    play_watching(name, frames, sets, |_, _| {})
}

/// [`play_with`], calling `watch` with the frame number and the simulation after each frame.
fn play_watching(
    name: &str,
    frames: Option<u32>,
    sets: &[(&str, &str)],
    mut watch: impl FnMut(u32, &Simulation),
) -> (Simulation, OrbitCamera) {
    let scenario = Scenario::load(&scenario_path(name)).unwrap();
    let mut params = Params::default();
    scenario.apply_initial(&mut params).unwrap();
    for (n, v) in sets {
        params.set(n, v).unwrap();
    }
    let frames = frames.unwrap_or(scenario.frames);
    let camera = scenario.camera.unwrap_or_default();
    let mut sim = Simulation::new(params).unwrap();
    let mut player = Player::new(scenario);
    for frame in 1..=frames {
        player.step(&mut sim).unwrap();
        watch(frame, &sim);
    }
    (sim, camera)
}

fn options(camera: OrbitCamera, view: ViewMode) -> FrameOptions {
    FrameOptions {
        camera,
        view,
        ..FrameOptions::default()
    }
}

fn check_snapshot(name: &str, image: &image::RgbaImage) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let golden = dir.join(format!("{name}.png"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(&dir).unwrap();
        image.save(&golden).unwrap();
        return;
    }
    let expected = image::open(&golden)
        .unwrap_or_else(|e| {
            panic!(
                "no golden {}: {e}; run with UPDATE_SNAPSHOTS=1",
                golden.display()
            )
        })
        .to_rgba8();
    let result = compare(image, &expected, 0.1);
    // Allow a sliver of pixels (0.5 %) for rasteriser differences between drivers.
    if result.differing * 200 > result.total {
        image.save(dir.join(format!("{name}.new.png"))).unwrap();
        result
            .diff
            .save(dir.join(format!("{name}.diff.png")))
            .unwrap();
        panic!(
            "{name}: {} of {} pixels differ from {}; see {name}.new.png and {name}.diff.png",
            result.differing,
            result.total,
            golden.display()
        );
    }
}

#[test]
fn snapshots_of_hang_wave_and_yank_strain() {
    let mut h = headless();
    for (name, view) in [
        ("hang", ViewMode::Shaded),
        ("wave", ViewMode::Shaded),
        ("yank", ViewMode::Strain),
    ] {
        let (sim, camera) = play(name, None);
        let image = h
            .render(&SceneView::of(&sim), &options(camera, view))
            .unwrap();
        let snapshot = if view == ViewMode::Strain {
            format!("{name}_strain")
        } else {
            name.to_string()
        };
        check_snapshot(&snapshot, &image);
    }
}

fn mask_stats(image: &image::RgbaImage) -> (f32, Vec2) {
    let mut count = 0usize;
    let mut sum = Vec2::ZERO;
    for (x, y, p) in image.enumerate_pixels() {
        if p[0] > 128 {
            count += 1;
            sum += Vec2::new(x as f32, y as f32);
        }
    }
    (
        count as f32 / (image.width() * image.height()) as f32,
        sum / count.max(1) as f32,
    )
}

#[test]
fn flag_covers_a_plausible_share_and_corner_is_sky() {
    let mut h = headless();
    let (sim, camera) = play("hang", None);
    let mask = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Mask))
        .unwrap();
    let (share, _) = mask_stats(&mask);
    assert!(
        (0.03..0.5).contains(&share),
        "flag covers {:.1} % of the image",
        share * 100.0
    );
    let shaded = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Shaded))
        .unwrap();
    let corner = shaded.get_pixel(0, 0);
    assert!(
        corner[2] > 150 && corner[2] > corner[0] + 20,
        "top-left pixel {:?} is sky blue",
        corner.0
    );
}

#[test]
fn in_wave_the_flag_follows_the_pole_on_screen() {
    let mut h = headless();
    // The wave's period is 30 frames: the pole is at +amplitude after 7 frames (a quarter) and
    // at −amplitude after 22.
    let mut centroids = Vec::new();
    let mut poles = Vec::new();
    for frames in [37, 52] {
        let (sim, camera) = play("wave", Some(frames));
        let mask = h
            .render(&SceneView::of(&sim), &options(camera, ViewMode::Mask))
            .unwrap();
        centroids.push(mask_stats(&mask).1);
        let top = sim.pole_capsule().foot + glam::Vec3::Y * 2.0;
        poles.push(camera.project(top, Vec2::new(W as f32, H as f32)).unwrap());
    }
    let pole_shift = poles[1].x - poles[0].x;
    let flag_shift = centroids[1].x - centroids[0].x;
    assert!(
        pole_shift.abs() > 10.0,
        "the pole moved on screen: {pole_shift}"
    );
    assert!(
        flag_shift * pole_shift > 0.0 && flag_shift.abs() > 5.0,
        "flag centroid moved {flag_shift} px with the pole's {pole_shift} px"
    );
}

/// Share of strongly super-elastic (red, ≥ about 1.7 τc) pixels within `radius` px of S.
fn hot_share_near_s(h: &mut Headless, name: &str) -> f32 {
    let (sim, camera) = play(name, None);
    let image = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Strain))
        .unwrap();
    let mask = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Mask))
        .unwrap();
    let size = Vec2::new(W as f32, H as f32);
    let s: Vec<Vec2> = sim
        .grid()
        .attached
        .iter()
        .filter_map(|&i| camera.project(sim.positions()[i as usize], size))
        .collect();
    let (mut cloth, mut hot) = (0usize, 0usize);
    for (x, y, p) in image.enumerate_pixels() {
        let near = s
            .iter()
            .any(|q| q.distance(Vec2::new(x as f32, y as f32)) < 30.0);
        if near && mask.get_pixel(x, y)[0] > 128 {
            cloth += 1;
            hot += (p[0] > 180 && p[1] < 90 && p[2] < 90) as usize;
        }
    }
    hot as f32 / cloth.max(1) as f32
}

#[test]
fn strain_view_is_hot_near_s_in_yank_and_not_in_hang() {
    let mut h = headless();
    let yank = hot_share_near_s(&mut h, "yank");
    let hang = hot_share_near_s(&mut h, "hang");
    eprintln!("hot share near S: yank {yank:.3}, hang {hang:.3}");
    assert!(yank > 0.2, "yank is hot near S: {yank}");
    // The ratio depends on the constraint pass's order (storage order gave 0.03 against 0.28,
    // the coloured order 0.13 against 0.26): the viewer's soft default springs leave `hang`
    // itself far over τc, which is what the strain view must show.
    assert!(
        hang < 0.7 * yank,
        "hang ({hang}) is cooler near S than yank ({yank})"
    );
}

#[test]
fn snapshot_of_the_whole_window_layout() {
    let mut h = Headless::new(960, 600, &default_flag()).unwrap_or_else(|e| panic!("{e}"));
    let (sim, camera) = play("hang", None);
    let mut viewer = drape::model::Viewer::new(sim.params().clone()).unwrap();
    viewer.sim = sim;
    viewer.camera = camera;
    viewer.stats.metrics = viewer.sim.metrics();
    let mut panel = drape::ui::PanelState::default();
    let image = drape::app::offscreen::render_with_panel(&mut h, &mut viewer, &mut panel).unwrap();
    check_snapshot("window_ui", &image);

    // Compare on: the paper's flag beside drape's, each with its status, the same pole.
    viewer.set_compare(Some("method=paper")).unwrap();
    // Solver times would print a different status every run.
    viewer.sim.set_stage_timing(false);
    if let Some(side) = &mut viewer.compare {
        side.sim.set_stage_timing(false);
    }
    for _ in 0..45 {
        viewer.step_now();
    }
    viewer.stats.metrics = viewer.sim.metrics();
    if let Some(side) = &mut viewer.compare {
        side.metrics = side.sim.metrics();
    }
    let image = drape::app::offscreen::render_with_panel(&mut h, &mut viewer, &mut panel).unwrap();
    check_snapshot("window_compare", &image);
}

#[test]
fn the_readme_scenario_example_parses_and_plays() {
    let readme =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let start = readme
        .find("```ron\n")
        .expect("the README has a RON example")
        + 7;
    let end = start + readme[start..].find("```").unwrap();
    let scenario =
        Scenario::parse(&readme[start..end], "README.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scenario.events.len(), 10);
    let mut params = Params::default();
    scenario.apply_initial(&mut params).unwrap();
    let mut sim = Simulation::new(params).unwrap();
    let mut player = Player::new(scenario);
    for _ in 0..99 {
        player.step(&mut sim).unwrap();
    }
    assert_eq!(sim.params().alpha, 0.5, "the Set event at frame 90 applied");
    assert!(sim.released(), "released at frame 95");
    player.step(&mut sim).unwrap();
    assert!(!sim.released(), "reset at frame 100");
    player.step(&mut sim).unwrap();
    player.step(&mut sim).unwrap();
    assert!(
        sim.pole().offset.z > 0.05,
        "the follow path drives the pole"
    );
    for _ in 102..120 {
        player.step(&mut sim).unwrap();
    }
    assert!(sim.positions().iter().all(|x| x.is_finite()));
}

/// The collision stages on, as the issue-9 scenes are meant to run.
const SOLID: [(&str, &str); 2] = [("self_collision", "true"), ("solid_pole", "true")];

#[test]
fn snapshots_and_checks_of_fold_wrap_and_drop() {
    let mut h = headless();
    // fold, as the drape preset runs it (the stages off: at 0.1-0.2 s a frame once the
    // corner is dragged, the stages would dominate the suite): the grabbed corner is held at
    // its target on the event's last frame (149).
    let (sim, camera) = play("fold", Some(149));
    let g = sim.grid();
    let corner = sim.positions()[g.index(g.nx - 1, g.ny - 1)];
    assert!(
        corner.distance(glam::Vec3::new(0.05, 2.35, 0.03)) < 1e-4,
        "fold: the corner is where it is pulled: {corner}"
    );
    let image = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Shaded))
        .unwrap();
    check_snapshot("fold", &image);

    // wrap with the stages: after the circles and 8 s of 6 m/s wind the flag has unwound,
    // its fly edge as far from the pole as a flag streaming out (within 10 % of its width).
    // The stages take the preset's 30 contact sub-steps (at 16 the wrapped flag tangles and
    // stays wound: README, "Self-collision").
    // On every frame the cloth is clear of itself and of the pole (the metrics are exact).
    let (sim, camera) = play_watching("wrap", None, &SOLID, |frame, sim| {
        let (g, x) = (sim.grid(), sim.positions());
        let through_itself = drape::sim::testing::self_intersections(g, x);
        let through_pole = drape::sim::testing::pole_crossings(g, x, &sim.pole_capsule());
        assert_eq!(
            (through_itself, through_pole),
            (0, 0),
            "wrap, frame {frame}: crossings of itself and of the pole"
        );
    });
    assert_eq!(sim.params().effective_substeps(), 30);
    let g = sim.grid();
    let axis = sim.pole_capsule().foot;
    let reach = (0..g.ny)
        .map(|j| {
            let p = sim.positions()[g.index(g.nx - 1, j)] - axis;
            (p.x * p.x + p.z * p.z).sqrt()
        })
        .sum::<f32>()
        / g.ny as f32;
    let width = sim.params().width;
    assert!(reach > 0.9 * width, "wrap: unwound, fly edge {reach} m out");
    assert_eq!(sim.recoveries(), 0);
    assert!(sim.pole().offset.length() < 1e-6, "the pole is home");
    let image = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Shaded))
        .unwrap();
    check_snapshot("wrap", &image);

    // drop, as the drape preset runs it (with the stages the pile by the pole tangles and
    // costs 0.1-0.2 s a frame: README, "Self-collision"): let go at frame 20, the flag lies
    // on the ground by frame 120, nowhere below it.
    let (sim, camera) = play("drop", None);
    assert!(sim.released());
    let ground = sim.params().ground_height;
    let (low, high) = sim
        .positions()
        .iter()
        .fold((f32::MAX, f32::MIN), |(l, h), p| (l.min(p.y), h.max(p.y)));
    assert!(
        low >= ground - 1e-4,
        "drop: nothing under the ground ({low})"
    );
    assert!(
        high < ground + 0.5,
        "drop: the flag has come down ({high} m)"
    );
    // It piles where it fell: smoothing, which once sent it skating metres away, keeps a
    // free cloth's momentum.
    let centroid =
        sim.positions().iter().copied().sum::<glam::Vec3>() / sim.positions().len() as f32;
    let d = centroid - sim.pole_capsule().foot;
    let off = Vec2::new(d.x, d.z).length();
    assert!(
        off < 0.5,
        "drop: it lies by the pole, its centre {off} m away ({centroid})"
    );
    let image = h
        .render(&SceneView::of(&sim), &options(camera, ViewMode::Shaded))
        .unwrap();
    check_snapshot("drop", &image);
}
