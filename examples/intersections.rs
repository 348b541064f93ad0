//! Where the cloth passes through itself in a scenario, frame by frame: `cargo run --release
//! --example intersections -- SCENARIO.ron FRAMES [name=value ...]`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scenario = drape::model::scenario::Scenario::load(std::path::Path::new(&args[1])).unwrap();
    let frames: u32 = args[2].parse().unwrap();
    let mut p = drape::sim::Params::default();
    scenario.apply_initial(&mut p).unwrap();
    for kv in &args[3..] {
        let (k, v) = kv.split_once('=').unwrap();
        p.set(k, v).unwrap();
    }
    let mut sim = drape::sim::Simulation::new(p).unwrap();
    let mut player = drape::model::scenario::Player::new(scenario);
    for f in 1..=frames {
        player.step(&mut sim).unwrap();
        let g = sim.grid();
        let pairs = drape::sim::testing::intersecting_pairs(g, sim.positions());
        if !pairs.is_empty() {
            let c = |i: u32| (i as usize % g.nx, i as usize / g.nx);
            let show: Vec<String> = pairs
                .iter()
                .take(4)
                .map(|&(e, t)| {
                    let e = g.edges[e as usize];
                    let t = g.triangles[t as usize];
                    format!("{:?}-{:?} x {:?}", c(e[0]), c(e[1]), t.map(c))
                })
                .collect();
            println!("frame {f}: {} pairs: {}", pairs.len(), show.join("; "));
        }
    }
}
