//! The seeing-matters campaign: `N` scenes of each of `blind_corner`, `doorway` and `clutter`,
//! flown by `vrf+cbf` with online replanning through the oracle, the depth camera and the
//! LiDAR (the last two also without the visibility bound), with exact one-sided 95 % upper
//! bounds on the contact rate and the belief-against-truth figures of each flight's summary:
//!
//! `cargo run --release --example sensing_campaign -- 100 1` (scenes per family, seed).

use quadnav::campaign::stats::upper_bound;
use quadnav::generate::{generate, Family, Settings};
use rayon::prelude::*;

const CONFIGS: [(&str, &[&str]); 5] = [
    ("oracle", &["sensing.model=oracle"]),
    ("depth", &["sensing.model=depth"]),
    (
        "depth, no visibility bound",
        &["sensing.model=depth", "sensing.map.visibility_bound=false"],
    ),
    ("lidar", &["sensing.model=lidar"]),
    (
        "lidar, no visibility bound",
        &["sensing.model=lidar", "sensing.map.visibility_bound=false"],
    ),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).map_or(Ok(100), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let settings = Settings::default();
    println!("| family | sensing | flights | with contact | 95 % upper bound | reached goal | overestimate steps / flight | visibility-limited s / flight | CPU s / flight |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for family in [Family::BlindCorner, Family::Doorway, Family::Clutter] {
        for (label, sets) in CONFIGS {
            let rows: Vec<_> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let g = generate(family, &settings, quadnav::generate::sub_seed(seed, i))
                        .expect("a scene");
                    let mut o: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
                    o.push("replan.enabled=true".into());
                    let scene = g.scene.with_overrides(o).expect("valid overrides");
                    let t = std::time::Instant::now();
                    let f = match quadnav::experiment::prepare(scene) {
                        Ok(p) => p.fly_summary(
                            "vrf+cbf"
                                .parse::<quadnav::control::ControllerSpec>()
                                .unwrap(),
                        ),
                        Err(e) => panic!("{family} {i}: {e}"),
                    };
                    (f, t.elapsed().as_secs_f64())
                })
                .collect();
            let k = rows.iter().filter(|(f, _)| f.contacts > 0).count() as u64;
            let goal = rows.iter().filter(|(f, _)| f.reached_goal).count();
            let over: f64 = rows
                .iter()
                .map(|(f, _)| {
                    f.perception
                        .as_ref()
                        .map_or(0.0, |p| p.overestimate_steps as f64)
                })
                .sum::<f64>()
                / n as f64;
            let vis: f64 = rows
                .iter()
                .map(|(f, _)| {
                    f.perception
                        .as_ref()
                        .map_or(0.0, |p| p.visibility_limited_s)
                })
                .sum::<f64>()
                / n as f64;
            let cpu: f64 = rows.iter().map(|(_, s)| s).sum::<f64>() / n as f64;
            println!(
                "| {family} | {label} | {n} | {k} | {:.2} % | {:.1} % | {over:.0} | {vis:.2} | {cpu:.2} |",
                100.0 * upper_bound(k, n, 0.95),
                100.0 * goal as f64 / n as f64
            );
        }
    }
    Ok(())
}
