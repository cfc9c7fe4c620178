//! A seeded mutational fuzz of the built-in scenes and of generated ones (`quadnav generate
//! mixed`, seeds 1..=12, every family): each case mutates a scene (see
//! `support/mutate.rs`), then `quadnav run CASE.toml` loads it and, when it loads, plans and
//! flies it, in a child process with a time, memory and file-size limit. Every case must end
//! flown or refused with a message: no panic, no abort (a signal), no hang.
//!
//! 2 000 cases by default (what CI runs); more on demand:
//! `QUADNAV_FUZZ_CASES=20000 QUADNAV_FUZZ_SEED=7 cargo test --release --test fuzz -- --nocapture`.
//! `QUADNAV_FUZZ_TIMEOUT_S` sets the time limit per case (default 30 s). Failing cases are kept
//! under `target/fuzz-failures/` with the command that reproduces them.

mod support;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Duration;
use support::{mutate, run_quadnav, Ending, Limits};

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Every controller, with and without the CBF safety filter.
const CONTROLLERS: [&str; 7] = ["pd", "se3", "imp", "srf", "vrf", "se3+cbf", "vrf+cbf"];

#[derive(Default)]
struct Tally {
    flown: u64,
    refused: u64,
    failures: Vec<(u64, Ending, Vec<String>)>,
    slowest: Duration,
}

#[test]
fn mutated_built_in_scenes_never_panic_abort_or_hang() {
    let cases = env_u64("QUADNAV_FUZZ_CASES", 2000);
    let seed = env_u64("QUADNAV_FUZZ_SEED", 1);
    let limits = Limits {
        time: Duration::from_secs(env_u64("QUADNAV_FUZZ_TIMEOUT_S", 30)),
        ..Limits::default()
    };
    let work = std::env::temp_dir().join(format!("quadnav-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let keep = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("../fuzz-failures");
    // The bases: the built-in scenes and generated scenes of every family.
    let mut bases: Vec<(String, String)> = quadnav::scene::BUILTIN
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    let settings = quadnav::generate::Settings::default();
    for g in 1..=12 {
        let s = quadnav::generate::generate(quadnav::generate::Family::Mixed, &settings, g)
            .expect("the default mixed family generates");
        bases.push((format!("generated-{}-{g}", s.drawn.name()), s.text));
    }
    let bases = &bases;
    let next = AtomicU64::new(0);
    let tally = Mutex::new(Tally::default());
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
        .min(4);
    let t0 = std::time::Instant::now();
    std::thread::scope(|s| {
        for w in 0..workers {
            let (work, keep, next, tally) = (&work, &keep, &next, &tally);
            s.spawn(move || {
                let dir = work.join(format!("w{w}"));
                std::fs::create_dir_all(&dir).unwrap();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= cases {
                        break;
                    }
                    run_case(i, seed, bases, &dir, keep, limits, tally);
                }
            });
        }
    });
    let t = tally.into_inner().unwrap();
    let count = |f: fn(&Ending) -> bool| t.failures.iter().filter(|(_, e, _)| f(e)).count();
    let panics = count(|e| matches!(e, Ending::Panic(_)));
    let aborts = count(|e| matches!(e, Ending::Abort(_) | Ending::Other(_)));
    let timeouts = count(|e| matches!(e, Ending::Timeout));
    println!(
        "fuzz: seed {seed}, {cases} cases in {:.1} s ({workers} workers): {} flown, {} refused with a message; panics {panics}, aborts {aborts}, timeouts {timeouts}; slowest case {:.2} s",
        t0.elapsed().as_secs_f64(),
        t.flown,
        t.refused,
        t.slowest.as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&work);
    if !t.failures.is_empty() {
        let mut report = String::new();
        for (i, e, m) in t.failures.iter().take(30) {
            report.push_str(&format!("case {i} ({}): {e:?}\n", m.join("; ")));
        }
        panic!(
            "{} of {cases} cases crashed or hung (kept under {}):\n{report}",
            t.failures.len(),
            keep.display()
        );
    }
}

fn run_case(
    i: u64,
    seed: u64,
    bases: &[(String, String)],
    dir: &Path,
    keep: &Path,
    limits: Limits,
    tally: &Mutex<Tally>,
) {
    // Half the cases mutate a built-in scene, half a generated one.
    let b = if i.is_multiple_of(2) {
        (i / 2 % 3) as usize
    } else {
        3 + (i / 2 % (bases.len() as u64 - 3)) as usize
    };
    let (name, base) = (&bases[b].0, &bases[b].1);
    let Some(case) = mutate::case(base, seed, i) else {
        return;
    };
    let file = dir.join("case.toml");
    std::fs::write(&file, &case.text).unwrap();
    let controller = CONTROLLERS[(i / 5 % 7) as usize];
    let args = [
        "run",
        "case.toml",
        "--controller",
        controller,
        "--no-report",
        "--out",
        "out",
        "-q",
    ];
    let (ending, _err, took) = run_quadnav(&args, dir, limits);
    let mut t = tally.lock().unwrap();
    t.slowest = t.slowest.max(took);
    match &ending {
        Ending::Success => t.flown += 1,
        Ending::Refused(_) => t.refused += 1,
        _ => {
            let _ = std::fs::create_dir_all(keep);
            let stem = format!("seed{seed}-case{i}-{name}");
            let _ = std::fs::write(keep.join(format!("{stem}.toml")), &case.text);
            let _ = std::fs::write(
                keep.join(format!("{stem}.txt")),
                format!(
                    "mutations: {}\nending: {ending:?}\nreproduce: quadnav {}\n",
                    case.mutations.join("; "),
                    args.join(" ").replace("case.toml", &format!("{stem}.toml"))
                ),
            );
            t.failures.push((i, ending, case.mutations));
        }
    }
}
