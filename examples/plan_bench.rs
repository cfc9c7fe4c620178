//! quadnav's side of the OMPL comparison (`bench/vs_ompl.sh`): RRT-Connect on one scene for N
//! seeds, then the taut shortcut of each raw path, each timed on its own.
//!
//! ```text
//! cargo run --release --example plan_bench -- SCENE.toml [--trials N] [--seed S] [--quiet]
//!     [--fingerprint]
//! ```
//!
//! Trial `k` takes the world's known view afresh and plans with seed `S + k` (S defaults to the scene's `planner.seed`) using the scene's
//! planner settings with the shortcut off; the shortcut is then run on the raw path with the same
//! margin and resolution. Per-trial lines (unless `--quiet`) and `SUMMARY` lines with medians are
//! printed in the same units as OMPL's harness (seconds, metres). Every path is re-checked at
//! 1 mm: the smallest clearance minus margin found is printed as `min_clear` (m, >= 0 means the
//! margin holds at the re-check). `--fingerprint` adds a line with an FNV-1a hash of the bits of
//! every raw and shortcut path, so that a change meant to leave the paths alone can be checked
//! to do so on any scene.

use quadnav::math::Vec3;
use quadnav::planning::shortcut::{path_length, shortcut};
use quadnav::planning::{rrt_connect, ClearanceQuery};
use quadnav::scene;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// FNV-1a over the bits of every coordinate of `path`, folded into `h`.
fn fold_hash(mut h: u64, path: &[Vec3]) -> u64 {
    for p in path {
        for x in p.to_array() {
            for b in x.to_bits().to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
            }
        }
    }
    h
}

/// Smallest clearance (m) along the polyline, sampled every `step` m.
fn min_clearance<C: ClearanceQuery>(world: &C, path: &[Vec3], step: f64) -> f64 {
    let mut worst = f64::INFINITY;
    for w in path.windows(2) {
        let n = ((w[0].distance(w[1]) / step).ceil() as usize).max(1);
        for k in 0..=n {
            worst = worst.min(world.clearance(w[0].lerp(w[1], k as f64 / n as f64)));
        }
    }
    worst
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut file = None;
    let mut trials = 200u64;
    let mut seed = None;
    let mut quiet = false;
    let mut fingerprint = false;
    let (mut h_raw, mut h_cut) = (0xcbf2_9ce4_8422_2325_u64, 0xcbf2_9ce4_8422_2325_u64);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .ok_or_else(|| format!("{name} needs a value"))?
                .parse::<u64>()
                .map_err(|e| format!("{name}: {e}"))
        };
        match a.as_str() {
            "--trials" => trials = value("--trials")?,
            "--seed" => seed = Some(value("--seed")?),
            "--quiet" => quiet = true,
            "--fingerprint" => fingerprint = true,
            _ if file.is_none() => file = Some(a.clone()),
            _ => return Err(format!("unexpected argument {a}")),
        }
    }
    let file = file.ok_or("usage: plan_bench SCENE.toml [--trials N] [--seed S] [--quiet]")?;
    let s = scene::load(&file, &[]).map_err(|e| e.to_string())?;
    let mut cfg = s.planner.clone();
    cfg.shortcut = false;
    let base = seed.unwrap_or(cfg.seed);
    let (mut t_raw, mut l_raw, mut t_cut, mut l_cut, mut verts) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut clear_raw, mut clear_cut) = (f64::INFINITY, f64::INFINITY);
    if !quiet {
        println!("trial seed success time_s length vertices iterations simp_time_s simp_length");
    }
    for k in 0..trials {
        cfg.seed = base.wrapping_add(k);
        // The world view is taken per trial, as `quadnav plan` does: its set-up (and any index it
        // builds while planning) is part of the planning time; the shortcut then reuses it, as
        // `rrt_connect` does with the shortcut on.
        let t0 = Instant::now();
        let known = s.world.known();
        let res = rrt_connect(&known, &s.bounds, s.start, s.goal, &cfg);
        let dt = t0.elapsed().as_secs_f64();
        let Ok(plan) = res else {
            if !quiet {
                println!("{k} {} 0 {dt:.6} nan 0 0 nan nan", cfg.seed);
            }
            continue;
        };
        let t1 = Instant::now();
        let cut = shortcut(
            &known,
            &s.bounds,
            &plan.raw_path,
            cfg.margin,
            cfg.resolution,
        );
        let dt_cut = t1.elapsed().as_secs_f64();
        let (lr, lc) = (path_length(&plan.raw_path), path_length(&cut));
        h_raw = fold_hash(h_raw, &plan.raw_path);
        h_cut = fold_hash(h_cut, &cut);
        clear_raw = clear_raw.min(min_clearance(&known, &plan.raw_path, 1e-3) - cfg.margin);
        clear_cut = clear_cut.min(min_clearance(&known, &cut, 1e-3) - cfg.margin);
        if !quiet {
            println!(
                "{k} {} 1 {dt:.6} {lr:.4} {} {} {dt_cut:.6} {lc:.4}",
                cfg.seed, plan.vertices, plan.iterations
            );
        }
        t_raw.push(dt);
        l_raw.push(lr);
        t_cut.push(dt_cut);
        l_cut.push(lc);
        verts.push(plan.vertices as f64);
    }
    let ok = t_raw.len();
    println!(
        "SUMMARY scene={} trials={trials} success={ok} rate={:.3}",
        s.name,
        ok as f64 / trials.max(1) as f64
    );
    println!("SUMMARY time_success_s median={:.6}", median(&mut t_raw));
    println!(
        "SUMMARY length_m median={:.4} | vertices median={:.0} | min_clear={:.4}",
        median(&mut l_raw),
        median(&mut verts),
        clear_raw
    );
    println!(
        "SUMMARY simplified length_m median={:.4} | simplify_time_s median={:.6} | min_clear={:.4}",
        median(&mut l_cut),
        median(&mut t_cut),
        clear_cut
    );
    if fingerprint {
        println!("FINGERPRINT raw={h_raw:016x} shortcut={h_cut:016x}");
    }
    Ok(())
}
