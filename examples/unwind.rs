//! Whether the flag unwinds after `wrap.ron`: the fly edge's mean distance from the pole's
//! axis (horizontal) at the end, against the same flag hanging in the same wind without the
//! circles. Usage: `cargo run --release --example unwind -- [name=value ...]`.

use drape::model::scenario::{Player, Scenario};
use drape::sim::{Params, Simulation};
use std::path::Path;

fn fly_edge_reach(sim: &Simulation) -> f32 {
    let g = sim.grid();
    let axis = sim.pole_capsule().foot;
    let column: Vec<f32> = (0..g.ny)
        .map(|j| {
            let p = sim.positions()[g.index(g.nx - 1, j)] - axis;
            (p.x * p.x + p.z * p.z).sqrt()
        })
        .collect();
    column.iter().sum::<f32>() / column.len() as f32
}

fn run(scenario: Scenario, sets: &[(String, String)]) -> (f32, u64) {
    let mut params = Params::default();
    scenario.apply_initial(&mut params).unwrap();
    for (n, v) in sets {
        params.set(n, v).unwrap();
    }
    let frames = scenario.frames;
    let mut sim = Simulation::new(params).unwrap();
    let mut player = Player::new(scenario);
    for _ in 0..frames {
        player.step(&mut sim).unwrap();
    }
    (fly_edge_reach(&sim), sim.recoveries())
}

fn main() {
    let sets: Vec<(String, String)> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.split_once('=')
                .map(|(n, v)| (n.to_string(), v.to_string()))
        })
        .collect();
    let wrap = Scenario::load(Path::new("assets/scenarios/wrap.ron")).unwrap();
    // The same wind without the circles: the hang value.
    let mut hang = wrap.clone();
    hang.events
        .retain(|e| !matches!(e.action, drape::model::scenario::Action::Circle { .. }));
    let (wrapped, r1) = run(wrap, &sets);
    let (hanging, r2) = run(hang, &sets);
    println!(
        "fly edge reach from the axis after wrap: {wrapped:.3} m; hanging: {hanging:.3} m; \
         ratio {:.2}; recoveries {r1}/{r2}",
        wrapped / hanging
    );
}
