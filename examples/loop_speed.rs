//! Closed-loop speed in simulated seconds per wall second: the se3 flight of each built-in scene
//! (1 kHz RK4, 200 Hz control) with its full log kept in memory, summary-only, its CSV text
//! alone, and flight plus CSV text.
//!
//! ```text
//! cargo run --release --example loop_speed -- [FLIGHTS]
//! ```
//!
//! Each figure is the best of 7 rounds of FLIGHTS flights (default 30): on a shared machine
//! the fastest round is the one least disturbed by other work, and the median round is printed
//! beside it. Single-threaded except the CSV text, which formats blocks of rows on rayon's pool
//! (`RAYON_NUM_THREADS=1` for one thread).

use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::output::log_csv;
use quadnav::scene;
use std::hint::black_box;
use std::time::Instant;

/// One timed mode: its name and the call that flies or formats once.
type Mode<'a> = (&'static str, Box<dyn FnMut() + 'a>);

/// Best and median time (s) per call of `f` over 7 rounds of `n` calls.
fn best_of(n: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut rounds: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_secs_f64() / n as f64
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    (rounds[0], rounds[3])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = match std::env::args().nth(1) {
        Some(a) => a
            .parse()
            .map_err(|_| format!("FLIGHTS must be a count, got `{a}`"))?,
        None => 30,
    };
    let kind = ControllerKind::Se3;
    println!("| scene | mode | best ms per flight | median ms | simulated s per wall s (best) |");
    println!("|---|---|---|---|---|");
    for (name, _) in scene::BUILTIN {
        let prepared = prepare(scene::load(name, &[])?)?;
        let flight = prepared.fly(kind);
        let simulated = flight.summary.physics_steps as f64 / prepared.scene.sim.physics_rate_hz;
        let modes: [Mode<'_>; 4] = [
            (
                "flight, log in memory",
                Box::new(|| {
                    black_box(prepared.fly(kind));
                }),
            ),
            (
                "flight, summary only",
                Box::new(|| {
                    black_box(prepared.fly_summary(kind));
                }),
            ),
            (
                "CSV text of the log",
                Box::new(|| {
                    black_box(log_csv(&flight.log));
                }),
            ),
            (
                "flight + CSV text",
                Box::new(|| {
                    black_box(log_csv(&prepared.fly(kind).log));
                }),
            ),
        ];
        for (mode, mut f) in modes {
            let (best, median) = best_of(n, &mut f);
            println!(
                "| {name} ({simulated:.0} s) | {mode} | {:.2} | {:.2} | {:.0} |",
                best * 1e3,
                median * 1e3,
                simulated / best
            );
        }
    }
    Ok(())
}
