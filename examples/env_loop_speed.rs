//! The learning environments' closed loop without Python: wall time per control step of the
//! loop `quadnav.vector.QuadnavVectorEnv` steps (the agent's acceleration through the
//! attitude layer, random actions of up to 5 m/s² per axis, a new episode after each contact
//! or end), one thread, with the exact η_min where the summary needs it (`summary_only`) and
//! where a contact does (`contacts_only`, the vector environment's).
//!
//! ```text
//! cargo run --release --example env_loop_speed -- [STEPS] [SCENE...]
//! ```
//!
//! Each figure is the best of 5 rounds of STEPS control steps (default 200 000): on a shared
//! machine the fastest round is the one least disturbed by other work. For instruction counts
//! (`valgrind --tool=callgrind`), `ENV_LOOP_ROUNDS=1 ENV_LOOP_MODE=contacts_only` runs one
//! round of that mode only. The observation, the
//! reward and the Python call are not included: this is what bounds the environment's speed.

use quadnav::control::AccelerationCommand;
use quadnav::experiment::prepare;
use quadnav::math::Vec3;
use quadnav::scene;
use quadnav::sim::{FixedReference, FlightOptions, Stepper};
use std::hint::black_box;
use std::time::Instant;

/// Seconds per control step of `steps` steps of `p` with `options` (xorshift actions, seed 1),
/// and the episodes started.
fn run(p: &quadnav::experiment::Prepared, options: &FlightOptions, steps: usize) -> (f64, usize) {
    let mission = p.mission();
    let mut cmd = AccelerationCommand::new(&p.scene.control, &p.scene.vehicle);
    let mut source = FixedReference(&p.reference);
    let mut stepper = Stepper::new(&mission, &cmd, options, &source);
    let mut x: u64 = 1;
    let mut uniform = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut episodes = 1;
    let t = Instant::now();
    for _ in 0..steps {
        cmd.acceleration = 5.0 * Vec3::new(uniform(), uniform(), uniform());
        if !stepper.step(&mission, &mut cmd, &mut source) || stepper.body().distance <= 0.0 {
            stepper = Stepper::new(&mission, &cmd, options, &source);
            episodes += 1;
        }
        black_box(stepper.state());
    }
    (t.elapsed().as_secs_f64() / steps as f64, episodes)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let steps: usize = match args.next() {
        Some(a) => a
            .parse()
            .map_err(|_| format!("STEPS must be a count, got `{a}`"))?,
        None => 200_000,
    };
    let mut scenes: Vec<String> = args.collect();
    if scenes.is_empty() {
        scenes = scene::BUILTIN.iter().map(|(n, _)| n.to_string()).collect();
    }
    let rounds: usize = std::env::var("ENV_LOOP_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let only = std::env::var("ENV_LOOP_MODE").ok();
    println!("| scene | exact η_min | best µs per control step | steps per s | episodes |");
    println!("|---|---|---|---|---|");
    for name in &scenes {
        let p = prepare(scene::load(name, &[])?)?;
        for (mode, options) in [
            ("summary_only", FlightOptions::summary_only()),
            ("contacts_only", FlightOptions::contacts_only()),
        ] {
            if only.as_deref().is_some_and(|m| m != mode) {
                continue;
            }
            let rounds: Vec<(f64, usize)> = (0..rounds).map(|_| run(&p, &options, steps)).collect();
            let (best, episodes) =
                rounds
                    .iter()
                    .copied()
                    .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
            println!(
                "| {name} | {mode} | {:.3} | {:.0} | {episodes} |",
                best * 1e6,
                1.0 / best
            );
        }
    }
    Ok(())
}
