//! How the contact stages fare over a range of contact sub-step counts (a tuning aid: their
//! results are chaotic in the sub-steps, so one count proves little). For each scene, with
//! `self_collision` and `solid_pole` on, and each count: the worst strain (over frames 91 to
//! 150 in still air, as `drape_settles_within_tau_c_in_still_air` takes it, else over all
//! frames), the frames through itself and through the pole, and the median solver ms a
//! frame on one thread; then each column's median over the counts.
//! `cargo run --release --example contact_sweep -- [SCENES] [COUNTS] [name=value ...]`, e.g.
//! `-- still,wave 21-36 method=drape`; the scenes are `still` and the files in
//! `assets/scenarios/` (default `still,hang,wave,drop,wrap,fold`), the counts a list or a
//! range (default `18,24,30`).

use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation};
use std::path::Path;
use std::time::Instant;

/// One run's results: worst strain, frames through itself, through the pole, median ms.
type Row = (f32, u32, u32, f64);

fn scene(name: &str) -> (Scenario, u32) {
    if name == "still" {
        let text = "Scenario(frames: 150, set: [(\"wind_speed\", \"0\")])";
        return (Scenario::parse(text, "still air").expect("a scenario"), 91);
    }
    let path = format!("assets/scenarios/{name}.ron");
    (
        Scenario::load(Path::new(&path)).expect("a scenario file"),
        1,
    )
}

fn run(name: &str, count: u32, sets: &[(String, String)]) -> Row {
    let (scenario, from) = scene(name);
    let mut params = Params {
        threads: 1,
        ..Params::default()
    };
    scenario.apply_initial(&mut params).expect("valid scene");
    for (n, v) in sets {
        params.set(n, v).expect("a valid name=value");
    }
    params.self_collision = true;
    params.solid_pole = true;
    params.contact_substeps = count;
    let frames = scenario.frames;
    let mut sim = Simulation::new(params).expect("valid parameters");
    let mut player = Player::new(scenario);
    let (mut strain, mut through_self, mut through_pole) = (0.0f32, 0, 0);
    let mut ms = Vec::with_capacity(frames as usize);
    for frame in 1..=frames {
        let t = Instant::now();
        player.step(&mut sim).expect("the scene plays");
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        let m = sim.metrics();
        if frame >= from {
            strain = strain.max(m.max_strain);
        }
        through_self += u32::from(m.self_intersections > 0);
        through_pole += u32::from(m.pole_crossings > 0);
    }
    (strain, through_self, through_pole, median(&mut ms))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn counts(arg: &str) -> Vec<u32> {
    if let Some((a, b)) = arg.split_once('-') {
        let (a, b): (u32, u32) = (a.parse().expect("a count"), b.parse().expect("a count"));
        return (a..=b).collect();
    }
    arg.split(',')
        .map(|c| c.parse().expect("a count"))
        .collect()
}

fn main() {
    let mut scenes = "still,hang,wave,drop,wrap,fold".to_string();
    let mut list = vec![18, 24, 30];
    let (mut sets, mut positional) = (Vec::new(), 0);
    for a in std::env::args().skip(1) {
        if let Some((n, v)) = a.split_once('=') {
            sets.push((n.to_string(), v.to_string()));
        } else {
            // The first word names the scenes, the second the counts, wherever the
            // name=value pairs stand.
            match positional {
                0 => scenes = a,
                _ => list = counts(&a),
            }
            positional += 1;
        }
    }
    println!("scene  sub-steps  strain  frames-through-itself  frames-through-pole  ms");
    for name in scenes.split(',') {
        let rows: Vec<Row> = list.iter().map(|&c| run(name, c, &sets)).collect();
        for (c, r) in list.iter().zip(&rows) {
            println!("{name}  {c}  {:.3}  {}  {}  {:.1}", r.0, r.1, r.2, r.3);
        }
        let col = |f: &dyn Fn(&Row) -> f64| median(&mut rows.iter().map(f).collect::<Vec<_>>());
        println!(
            "{name}  median  {:.3}  {:.1}  {:.1}  {:.1}",
            col(&|r| r.0 as f64),
            col(&|r| r.1 as f64),
            col(&|r| r.2 as f64),
            col(&|r| r.3)
        );
    }
}
