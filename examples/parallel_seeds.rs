//! 100 seeded flights in parallel with rayon: the office scene planned with seeds 1..=100,
//! each flown by vrf in the summary-only mode (no per-step log kept). Every scene, plan and
//! flight is `Send + Sync`, and the same seed gives the same result whatever the thread.
//!
//! `cargo run --release --example parallel_seeds`

use quadnav::prelude::*;
use rayon::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = Scene::builtin("office")?;
    let summaries: Vec<Result<Summary, PrepareError>> = (1..=100u64)
        .into_par_iter()
        .map(|seed| {
            let mut scene = base.clone();
            scene.planner.seed = seed;
            let p = prepare(scene)?;
            Ok(p.fly_summary(ControllerKind::Vrf))
        })
        .collect();
    let mut ok = 0;
    let mut contacts = 0;
    let mut worst = f64::INFINITY;
    for s in summaries {
        let s = s?;
        ok += s.reached_goal as usize;
        contacts += s.contacts;
        worst = worst.min(s.min_eta_min_m);
    }
    println!("vrf on office, seeds 1..=100: {ok} reached the goal, {contacts} contacts, smallest η_min {worst:.3} m");
    Ok(())
}
