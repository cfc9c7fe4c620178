//! Flies a scene with each sensor model and prints what the sensor saw against the truth:
//! `cargo run --release --example sensed_flight -- office vrf+cbf`.

use quadnav::control::ControllerSpec;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map_or("office", |s| s.as_str());
    let spec: ControllerSpec = args.get(2).map_or("vrf+cbf", |s| s.as_str()).parse()?;
    let extra: Vec<String> = args.iter().skip(3).cloned().collect();
    for model in ["oracle", "depth", "lidar"] {
        let mut o = vec![format!("sensing.model={model}")];
        o.extend(extra.iter().cloned());
        let p = quadnav::experiment::prepare(quadnav::scene::load(scene, o)?)?;
        let t = std::time::Instant::now();
        let f = p.fly_summary(spec);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{scene} {spec} {model:6}: {:?} contacts {} min_eta {:.3} goal {} t {:.1} s  ({ms:.0} ms) {}",
            f.outcome,
            f.contacts,
            f.min_eta_min_m,
            f.reached_goal,
            f.flight_time_s,
            f.perception
                .as_ref()
                .map(|p| format!(
                    "scans {} min_sensed {:?} over {} vis {:.2} s map {}",
                    p.scans, p.min_sensed_clearance_m, p.overestimate_steps, p.visibility_limited_s, p.max_map_points
                ))
                .unwrap_or_default()
        );
    }
    Ok(())
}
