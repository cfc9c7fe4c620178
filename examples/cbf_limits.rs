//! The measured limits of the safety filter (docs/SAFETY.md, "Measured limits"): sweeps of the
//! intruder speed, the sensing latency, the sensing noise and the disturbance force, each
//! flown by the `+cbf` controllers for several seeds, printing contacts per value as a
//! Markdown table row. Run: `cargo run --release --example cbf_limits [sweep]` with sweep one
//! of `speed`, `latency`, `latency_compensated`, `noise`, `velocity_noise`, `force`, `margin` (default: all).

use quadnav::control::ControllerSpec;
use quadnav::experiment::prepare;
use quadnav::scene;

/// What one sweep value gave: flights with a contact, flights, flights that reached the goal,
/// fallback steps, smallest η_min (m), smallest barrier value the filter saw (m).
type Outcome = (usize, usize, usize, usize, f64, f64);

/// Flies `ctrls` on `scene` with `sets` for seeds 1..=`seeds`.
fn run(scene: &str, sets: &[String], ctrls: &[&str], seeds: u64) -> Outcome {
    let (mut contacts, mut n, mut reached, mut fallback, mut eta) = (0, 0, 0, 0, f64::INFINITY);
    let mut barrier = f64::INFINITY;
    for seed in 1..=seeds {
        let mut s = sets.to_vec();
        s.push(format!("planner.seed={seed}"));
        let p = prepare(scene::load(scene, &s).expect("scene")).expect("plans");
        for c in ctrls {
            let sum = p.fly_summary(c.parse::<ControllerSpec>().unwrap());
            n += 1;
            contacts += usize::from(sum.contacts > 0);
            reached += usize::from(sum.reached_goal);
            fallback += sum.filter_fallback_steps;
            eta = eta.min(sum.min_eta_min_m);
            barrier = barrier.min(sum.min_barrier.unwrap_or(f64::INFINITY));
        }
    }
    (contacts, n, reached, fallback, eta, barrier)
}

fn row(label: &str, r: Outcome) {
    println!(
        "| {label} | {}/{} | {}/{} | {} | {:.3} | {:.3} |",
        r.0, r.1, r.2, r.1, r.3, r.4, r.5
    );
}

fn header(title: &str) {
    println!("\n{title}\n\n| value | flights with contact | goal reached | fallback steps | min η_min (m) | min barrier (m) |\n|---|---|---|---|---|---|");
}

const ALL: [&str; 5] = ["pd+cbf", "se3+cbf", "imp+cbf", "srf+cbf", "vrf+cbf"];
const HEAD_ON: &str = "tests/data/ball_head_on.toml";
const CROSSING: &str = "tests/data/ball_crossing.toml";

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    let on = |s: &str| which == "all" || which == s;
    if on("speed") {
        for (scene, dir) in [(HEAD_ON, [-1.0, 0.0]), (CROSSING, [0.0, -1.0])] {
            header(&format!("Intruder speed w (m/s), {scene}, seeds 1..5"));
            for w in [1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0] {
                let sets = vec![
                    format!(
                        "obstacle.0.motion.velocity=[{}, {}, 0.0]",
                        dir[0] * w,
                        dir[1] * w
                    ),
                    format!("obstacle.0.motion.start_time={}", 5.0 - 4.0 / w),
                ];
                row(&format!("{w}"), run(scene, &sets, &ALL, 5));
            }
        }
    }
    if on("latency") {
        for w in [1.0, 2.0] {
            header(&format!(
                "Sensing latency L (s), {HEAD_ON} at w = {w} m/s, seeds 1..5"
            ));
            for l in [0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5] {
                let sets = vec![
                    format!("obstacle.0.motion.velocity=[{}, 0.0, 0.0]", -w),
                    format!("obstacle.0.motion.start_time={}", 5.0 - 4.0 / w),
                    format!("sensing.latency_s={l}"),
                ];
                row(&format!("{l}"), run(HEAD_ON, &sets, &ALL, 5));
            }
        }
    }
    if on("latency_compensated") {
        for w in [1.0, 2.0] {
            header(&format!(
                "Sensing latency L (s) with control.cbf.latency_compensation_s = L, {HEAD_ON} at w = {w} m/s, seeds 1..5"
            ));
            for l in [0.0, 0.05, 0.1, 0.2, 0.3, 0.5] {
                let sets = vec![
                    format!("obstacle.0.motion.velocity=[{}, 0.0, 0.0]", -w),
                    format!("obstacle.0.motion.start_time={}", 5.0 - 4.0 / w),
                    format!("sensing.latency_s={l}"),
                    format!("control.cbf.latency_compensation_s={l}"),
                ];
                row(&format!("{l}"), run(HEAD_ON, &sets, &ALL, 5));
            }
        }
    }
    if on("noise") {
        header(&format!(
            "Obstacle position noise σ_p (m), {CROSSING}, seeds 1..20"
        ));
        for sp in [0.0, 0.01, 0.02, 0.05, 0.1, 0.2] {
            let sets = vec![format!("sensing.position_noise_m={sp}")];
            row(
                &format!("{sp}"),
                run(CROSSING, &sets, &["vrf+cbf", "se3+cbf"], 20),
            );
        }
    }
    if on("velocity_noise") {
        header(&format!(
            "Obstacle velocity noise σ_v (m/s), {HEAD_ON}, seeds 1..20"
        ));
        for sv in [0.0, 0.1, 0.3, 1.0, 2.0] {
            let sets = vec![format!("sensing.velocity_noise_mps={sv}")];
            row(
                &format!("{sv}"),
                run(HEAD_ON, &sets, &["vrf+cbf", "se3+cbf"], 20),
            );
        }
    }
    if on("force") {
        header("Disturbance force (N, towards the fence, 6–8 s), outdoor, seeds 1..5");
        for f in [3.0, 5.0, 8.0, 10.0, 12.0, 15.0] {
            let sets = vec![format!("disturbance.0.force=[0.0, {f}, 0.0]")];
            row(&format!("{f}"), run("outdoor", &sets, &ALL, 5));
        }
    }
    if on("margin") {
        header(
            "Safety distance d_s (m) against the attitude lag, ball head-on at 3 m/s, seeds 1..5",
        );
        for ds in [0.0, 0.01, 0.02, 0.05, 0.1] {
            let sets = vec![
                "obstacle.0.motion.velocity=[-3.0, 0.0, 0.0]".to_string(),
                format!("obstacle.0.motion.start_time={}", 5.0 - 4.0 / 3.0),
                format!("control.cbf.safety_distance_m={ds}"),
            ];
            row(&format!("{ds}"), run(HEAD_ON, &sets, &ALL, 5));
        }
    }
}
