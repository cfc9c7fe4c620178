//! Golden flights: the SHA-256 of every built-in scene's flights (each controller, plain and
//! `+cbf`, seeds 1..3: the CSV text and the summary) and of a 200-scene `mixed` campaign's
//! flights.csv, against `tests/data/golden.txt`.
//!
//! A refactoring must leave every one of them unchanged. A change that is meant to change
//! flights rewrites the file with `QUADNAV_BLESS=1 cargo test --release --test golden`, and the
//! diff of tests/data/golden.txt shows which flights it changed (say why in the commit).

use quadnav::campaign::{run, Definition, Request, RunOptions};
use quadnav::control::ControllerSpec;
use quadnav::experiment::prepare;
use quadnav::output::log_csv;
use quadnav::scene;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::PathBuf;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden.txt");

fn hash(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

fn flights() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (name, _) in scene::BUILTIN {
        for seed in 1..=3u64 {
            let s = scene::load(name, [format!("planner.seed={seed}").as_str()]).unwrap();
            let p = prepare(s).unwrap();
            for spec in ControllerSpec::ALL {
                let f = p.fly(spec);
                let key = format!("{name} seed={seed} {spec}");
                out.insert(format!("{key} csv"), hash(log_csv(&f.log).as_bytes()));
                let json = serde_json::to_string(&f.summary).unwrap();
                out.insert(format!("{key} summary"), hash(json.as_bytes()));
            }
        }
    }
    out
}

fn campaign() -> (String, String) {
    let dir: PathBuf = std::env::temp_dir().join(format!("quadnav-golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let def = Definition::from_request(&Request {
        family: Some("mixed".into()),
        scenes: None,
        count: Some(200),
        controllers: vec!["se3".into(), "vrf+cbf".into()],
        seed: 1,
        set: Vec::new(),
        sweep: Vec::new(),
    })
    .unwrap();
    let opts = RunOptions {
        out: dir.clone(),
        jobs: None,
        shard: None,
        quiet: true,
        keep_logs: false,
    };
    run(&def, &opts).unwrap();
    let csv = std::fs::read(dir.join("flights.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (
        "campaign mixed count=200 se3,vrf+cbf seed=1 flights.csv".into(),
        hash(&csv),
    )
}

#[test]
fn every_golden_flight_is_bit_identical() {
    let mut now = flights();
    let (k, v) = campaign();
    now.insert(k, v);
    let text: String = now.iter().map(|(k, v)| format!("{k} {v}\n")).collect();
    if std::env::var_os("QUADNAV_BLESS").is_some() {
        std::fs::write(GOLDEN, &text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(GOLDEN).unwrap();
    let before: BTreeMap<&str, &str> = golden.lines().filter_map(|l| l.rsplit_once(' ')).collect();
    let changed: Vec<String> = now
        .iter()
        .filter(|(k, v)| before.get(k.as_str()) != Some(&v.as_str()))
        .map(|(k, v)| {
            format!(
                "{k}: {} now {v}",
                before.get(k.as_str()).copied().unwrap_or("(new)")
            )
        })
        .collect();
    let gone: Vec<&&str> = before.keys().filter(|k| !now.contains_key(**k)).collect();
    assert!(
        changed.is_empty() && gone.is_empty(),
        "{} of {} golden flights changed (a change meant to change flights: \
         QUADNAV_BLESS=1 cargo test --release --test golden, and say why):\n{}\nmissing: {gone:?}",
        changed.len(),
        now.len(),
        changed.join("\n")
    );
}
