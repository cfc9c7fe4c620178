//! The safety filter on the command line: `+cbf` names and `--replan` are accepted, the CSV
//! ends with the filter columns and summary.json carries the filter and replanning keys.

use std::path::PathBuf;
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadnav-cbf-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn run_with_a_filtered_controller_and_replanning_writes_the_filter_outputs() {
    let out = temp("run");
    let crate_scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/aisle_crate.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_quadnav"))
        .args([
            "-q",
            "run",
            crate_scene,
            "--controller",
            "vrf+cbf",
            "--replan",
        ])
        .args(["--no-report", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.join("aisle_crate");
    let csv = std::fs::read_to_string(dir.join("vrf+cbf.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",cbf_active,cbf_slack,cbf_fallback,cbf_min_barrier"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let s = &summary[0];
    assert_eq!(s["controller"], "vrf+cbf");
    assert_eq!(s["contacts"], 0);
    assert_eq!(s["reached_goal"], true);
    assert!(s["replans"].as_u64().unwrap() >= 1);
    assert_eq!(s["replan_events"][0]["cause"], "blocked");
    for key in [
        "filter_active_s",
        "filter_infeasible_steps",
        "filter_fallback_steps",
        "min_barrier",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_unknown_suffix_is_an_error_naming_the_allowed_names() {
    let out = temp("bad");
    let o = Command::new(env!("CARGO_BIN_EXE_quadnav"))
        .args([
            "run",
            "office",
            "--controller",
            "vrf+qp",
            "--no-report",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--controller") && err.contains("+cbf"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
