//! The command-line tool as a user drives it: the output contract, JSON planning trials,
//! built-in scenes as templates, and errors (never panics) on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn quadnav(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadnav"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadnav-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const CONTRACT_COLUMNS: &str = "t,ref_x,ref_y,ref_z,x,y,z,vx,vy,vz,roll,pitch,yaw,thrust,tau_x,tau_y,tau_z,fr_x,fr_y,fr_z,eta_min,tracking_error,cbf_h";
const SUMMARY_KEYS: [&str; 12] = [
    "controller",
    "outcome",
    "contacts",
    "contact_time_s",
    "min_eta_min_m",
    "rms_tracking_error_m",
    "max_tracking_error_m",
    "peak_repulsive_force_n",
    "peak_thrust_n",
    "control_effort",
    "reached_goal",
    "seed",
];

#[test]
fn compare_writes_the_output_contract() {
    let dir = temp("compare");
    let o = quadnav(
        &[
            "compare",
            "moving",
            "--controllers",
            "se3,vrf",
            "--seed",
            "3",
            "--out",
            "out",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = dir.join("out/moving");
    for c in ["se3", "vrf"] {
        let text = std::fs::read_to_string(scene.join(format!("{c}.csv"))).unwrap();
        let header = text.lines().next().unwrap();
        assert!(header.starts_with(CONTRACT_COLUMNS), "{header}");
        let n = header.split(',').count();
        let rows: Vec<&str> = text.lines().skip(1).collect();
        assert!(rows.len() > 1000);
        assert!(rows.iter().all(|r| r.split(',').count() == n));
        // Time runs at the controller rate (200 Hz).
        let t1: f64 = rows[1].split(',').next().unwrap().parse().unwrap();
        assert!((t1 - 0.005).abs() < 1e-12);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scene.join("summary.json")).unwrap())
            .unwrap();
    let arr = summary.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for s in arr {
        for k in SUMMARY_KEYS {
            assert!(s.get(k).is_some(), "summary lacks `{k}`: {s}");
        }
        assert_eq!(s["seed"], 3);
    }
    assert_eq!(arr[0]["controller"], "se3");
    assert!(arr[0]["contacts"].as_u64().unwrap() >= 1);
    assert_eq!(arr[1]["contacts"], 0);
    // The effective scene is recorded and can be flown again.
    assert!(scene.join("plan.json").exists());
    let o = quadnav(&["plan", "out/moving/scene.toml", "--json"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    // No temporary files are left behind.
    for e in std::fs::read_dir(&scene).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "{name}");
    }
}

#[test]
fn run_flies_one_controller_with_overrides() {
    let dir = temp("run");
    let o = quadnav(
        &[
            "run",
            "office",
            "--controller",
            "pd",
            "--set",
            "duration=14",
            "--out",
            "o",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.join("o/office/pd.csv")).unwrap();
    // 14 s reference + 5 s settle at 200 Hz, plus the t = 0 row.
    assert_eq!(text.lines().count() - 1, 19 * 200 + 1);
}

#[test]
fn plan_json_prints_one_object_per_trial_with_the_contract_keys() {
    let dir = temp("plan");
    let o = quadnav(
        &["plan", "office", "--trials", "4", "--seed", "10", "--json"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    for (k, v) in lines.iter().enumerate() {
        assert_eq!(v["seed"], 10 + k as u64);
        assert_eq!(v["success"], true);
        assert!(v["time_s"].as_f64().unwrap() >= 0.0);
        assert!(v["length_m"].as_f64().unwrap() > 8.0);
        assert!(v["vertices"].as_u64().unwrap() >= 2);
    }
}

#[test]
fn built_in_scenes_are_listed_and_shown_as_templates_that_load() {
    let dir = temp("scenes");
    let o = quadnav(&["scenes"], &dir);
    let list = String::from_utf8(o.stdout).unwrap();
    for n in ["office", "outdoor", "moving"] {
        assert!(list.contains(n), "{list}");
        let o = quadnav(&["scene", "show", n], &dir);
        assert!(o.status.success());
        let path = dir.join(format!("{n}.toml"));
        std::fs::write(&path, &o.stdout).unwrap();
        let o = quadnav(&["plan", path.to_str().unwrap()], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

#[test]
fn bad_input_gets_an_error_naming_what_is_wrong_and_no_panic() {
    let dir = temp("bad");
    std::fs::write(dir.join("broken.toml"), "name = \"b\"\nstart = [0.0, 0.0\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["run", "office", "--controller", "lqr"], "lqr"),
        (&["compare", "office", "--controllers", "se3,nope"], "nope"),
        (&["compare", "atlantis"], "atlantis"),
        (
            &[
                "run",
                "office",
                "--controller",
                "vrf",
                "--set",
                "control.vrf.eta0=-1",
            ],
            "control.vrf.eta0",
        ),
        (
            &[
                "run",
                "office",
                "--controller",
                "imp",
                "--set",
                "control.impedance.virtual_mass=0.3",
            ],
            "virtual_mass",
        ),
        (&["plan", "broken.toml"], "broken.toml"),
        (&["plan", "office", "--trials", "0"], "trials"),
        (
            &["plan", "office", "--set", "planner.max_iterations=1"],
            "planning failed",
        ),
        (
            &[
                "run",
                "office",
                "--controller",
                "vrf",
                "--set",
                "planner.max_iterations=1",
            ],
            "planning failed",
        ),
        (&["scene", "show", "nowhere"], "nowhere"),
        (
            &["run", "office", "--controller", "vrf", "--seed=-4"],
            "seed",
        ),
        (
            &["run", "office", "--controller", "vrf", "--bogus"],
            "--bogus",
        ),
    ];
    for (args, word) in cases {
        let o = quadnav(args, &dir);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains(word), "{args:?}: `{err}` lacks `{word}`");
    }
}
