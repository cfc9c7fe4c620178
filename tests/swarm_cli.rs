//! `quadnav swarm`: generate, run (results folder with the recording and the report) and
//! campaign, as a user types them.

use std::path::PathBuf;
use std::process::Command;

fn quadnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quadnav"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `quadnav swarm campaign` of `vrf+cbf` over `count` swaps of `n` vehicles into `out`, with
/// `extra` arguments.
fn swap_campaign(n: usize, count: usize, out: &str, extra: &[&str]) -> std::process::Output {
    let (n, count) = (format!("swap.n={n}"), count.to_string());
    let mut a = vec![
        "swarm",
        "campaign",
        "--family",
        "swap",
        "--param",
        &n,
        "--count",
        &count,
        "--controllers",
        "vrf+cbf",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    quadnav(&a)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadnav-swarm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn generate_run_and_campaign_write_what_they_say() {
    let dir = tmp("run");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("swap4.toml");
    let s = scene.to_str().unwrap();
    // GIVEN a generated swap of 4
    let g = quadnav(&[
        "swarm", "generate", "swap", "--param", "swap.n=4", "--seed", "2", "--out", s,
    ]);
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    // WHEN it is flown into a results folder with the report
    let out = dir.join("res");
    let r = quadnav(&[
        "swarm",
        "run",
        s,
        "--out",
        out.to_str().unwrap(),
        "--report",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    // THEN the figures are printed and every file is there, one CSV and summary per vehicle
    assert!(
        text.contains("4 at their goals") && text.contains("vehicle contacts 0"),
        "{text}"
    );
    for f in [
        "fleet.json",
        "pairs.csv",
        "scene.toml",
        "fleet.mcap",
        "report/index.html",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for v in 0..4 {
        assert!(out.join(format!("vehicles/v{v}.csv")).is_file());
        assert!(out.join(format!("vehicles/v{v}.json")).is_file());
    }
    let fleet: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fleet.json")).unwrap()).unwrap();
    assert_eq!(fleet["summary"]["vehicles"], 4);
    assert_eq!(fleet["vehicles"][3], "v3");
    // AND a folder holding someone else's files is refused, and left alone
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let e = quadnav(&["swarm", "run", s, "--out", other.to_str().unwrap()]);
    assert!(!e.status.success());
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(
        err.contains("notes.txt") && err.contains("did not write"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(other.join("notes.txt")).unwrap(),
        "mine"
    );
    // AND a campaign writes its table and statistics
    let c = dir.join("camp");
    let k = swap_campaign(3, 3, c.to_str().unwrap(), &[]);
    assert!(k.status.success(), "{}", String::from_utf8_lossy(&k.stderr));
    let rows = std::fs::read_to_string(c.join("fleets.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4);
    assert!(rows.starts_with("scene_index,scene,scene_seed,controller,vehicles,outcome"));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(c.join("swarm.json")).unwrap()).unwrap();
    assert_eq!(stats["controllers"][0]["scenes"], 3);
    // AND a bad parameter names itself and the allowed range
    let b = quadnav(&["swarm", "generate", "swap", "--param", "swap.n=0"]);
    assert!(!b.status.success());
    assert!(String::from_utf8_lossy(&b.stderr).contains("swap.n=0"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_campaign_takes_scene_overrides_and_names_a_bad_one() {
    let dir = tmp("set");
    // GIVEN a small swap campaign with a fleet field set for every scene, on chosen scenes
    let k = swap_campaign(
        3,
        4,
        dir.to_str().unwrap(),
        &["--scenes", "1,3", "--set", "fleet.responsibility=1"],
    );
    assert!(k.status.success(), "{}", String::from_utf8_lossy(&k.stderr));
    // THEN it flies those scenes and records the override with the statistics
    let rows = std::fs::read_to_string(dir.join("fleets.csv")).unwrap();
    let idx: Vec<&str> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(idx, ["1", "3"]);
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("swarm.json")).unwrap()).unwrap();
    assert_eq!(stats["overrides"][0], "fleet.responsibility=1");
    assert_eq!(stats["controllers"][0]["scenes"], 2);
    // AND the override changes the flights: the same scenes with the default share differ
    let base = tmp("set-base");
    let b = swap_campaign(3, 4, base.to_str().unwrap(), &["--scenes", "1,3"]);
    assert!(b.status.success());
    assert_ne!(
        std::fs::read_to_string(base.join("fleets.csv")).unwrap(),
        rows
    );
    // AND a bad override, or a scene index beyond the count, is refused before anything flies,
    // naming the field and what is allowed
    for (args, want) in [
        (
            vec!["--set", "fleet.responsibility=2"],
            vec!["fleet.responsibility", "(0, 1]"],
        ),
        (
            vec!["--set", "fleet.pair_margin_m=-1"],
            vec!["fleet.pair_margin_m", "[0, 10]"],
        ),
        (vec!["--set", "fleet.wings=2"], vec!["fleet"]),
        (vec!["--scenes", "4"], vec!["--scenes 4", "--count 4"]),
    ] {
        let out = tmp("set-bad");
        let e = swap_campaign(3, 4, out.to_str().unwrap(), &args);
        let text = String::from_utf8_lossy(&e.stderr);
        assert!(!e.status.success(), "{args:?}");
        for w in want {
            assert!(text.contains(w), "{args:?}: {text}");
        }
        assert!(!out.join("fleets.csv").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_users_files_in_a_swarm_results_folder_are_never_replaced() {
    let dir = tmp("planted");
    let scene = dir.join("swap4.toml");
    std::fs::create_dir_all(&dir).unwrap();
    let s = scene.to_str().unwrap();
    let g = quadnav(&[
        "swarm", "generate", "swap", "--param", "swap.n=4", "--out", s,
    ]);
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let (run, camp) = (dir.join("run"), dir.join("camp"));
    let (r, c) = (run.to_str().unwrap(), camp.to_str().unwrap());
    let fly_run = || quadnav(&["swarm", "run", s, "--out", r, "--report", "--overwrite"]);
    let fly_camp = || swap_campaign(4, 2, c, &["--overwrite"]);
    // GIVEN a run's and a campaign's results folders, which the same runs replace
    for _ in 0..2 {
        assert!(fly_run().status.success());
        assert!(fly_camp().status.success());
    }
    // WHEN the user puts a file of their own at every depth, and the runs go again (even
    // with --overwrite)
    let mut planted = Vec::new();
    for root in [&run, &camp] {
        let mut dirs = vec![root.clone()];
        while let Some(d) = dirs.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    dirs.push(p);
                }
            }
            let mine = d.join("MINE.txt");
            std::fs::write(&mine, "the user's").unwrap();
            planted.push(mine);
        }
    }
    assert!(planted.len() >= 4, "{planted:?}");
    // THEN both are refused naming the file, and every planted file is as it was
    for out in [fly_run(), fly_camp()] {
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("MINE.txt") && err.contains("did not write"),
            "{err}"
        );
    }
    for p in &planted {
        assert_eq!(
            std::fs::read_to_string(p).unwrap(),
            "the user's",
            "{}",
            p.display()
        );
    }
    // AND a file of the user's where a result would go is never replaced either
    let fresh = dir.join("fresh");
    std::fs::create_dir_all(&fresh).unwrap();
    std::fs::write(fresh.join("fleets.csv"), "the user's").unwrap();
    let out = swap_campaign(4, 1, fresh.to_str().unwrap(), &[]);
    assert!(!out.status.success());
    assert_eq!(
        std::fs::read_to_string(fresh.join("fleets.csv")).unwrap(),
        "the user's"
    );
}
