//! Several vehicles in one scene: the fleet loop against the single-vehicle loop, the shared
//! pairwise rows, the right-hand rule, the families and the scene format's errors.

use quadnav::experiment::prepare;
use quadnav::sim::FlightOptions;
use quadnav::swarm::families::{generate, generate_with, Params, SwarmFamily};
use quadnav::swarm::{self, scene};

fn pair(controller: &str, gap: f64) -> String {
    format!(
        r#"
name = "pair"
bounds = {{ min = [-5, -4, 0], max = [5, 4, 3] }}
duration = 6
[[vehicle]]
name = "a"
start = [-2.5, 0, 1.5]
goal = [2.5, {gap}, 1.5]
controller = "{controller}"
[[vehicle]]
name = "b"
start = [2.5, {gap}, 1.5]
goal = [-2.5, 0, 1.5]
controller = "{controller}"
"#
    )
}

#[test]
fn a_fleet_of_one_flies_the_single_vehicle_flight_bit_for_bit() {
    // GIVEN the office scene read as a fleet of one (a single-vehicle scene file)
    for c in ["vrf", "vrf+cbf", "se3+cbf"] {
        let text = quadnav::scene::builtin_text("office").unwrap();
        let fleet = scene::parse(text, "office.toml", &[format!("controllers=[\"{c}\"]")]).unwrap();
        assert_eq!(fleet.vehicles.len(), 1);
        // WHEN flown by the fleet loop and by Prepared::fly
        let f = swarm::prepare(fleet)
            .unwrap()
            .fly(&FlightOptions::default());
        let single = prepare(quadnav::scene::load("office", []).unwrap())
            .unwrap()
            .fly(c.parse::<quadnav::control::ControllerSpec>().unwrap());
        // THEN every logged step and the summary are the same bits
        assert_eq!(f.flights[0].log.len(), single.log.len(), "{c}");
        for (a, b) in f.flights[0].log.iter().zip(&single.log) {
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{c} at t = {}", a.t);
        }
        assert_eq!(f.flights[0].summary, single.summary, "{c}");
        assert_eq!(f.summary.vehicle_contacts, 0);
        assert_eq!(f.summary.min_separation_m, f64::INFINITY);
    }
}

#[test]
fn two_vehicles_head_on_with_the_filter_pass_without_contact_and_without_it_collide() {
    // GIVEN two vehicles swapping places exactly head on (the symmetric case)
    let with = scene::parse(&pair("vrf+cbf", 0.0), "pair.toml", &[]).unwrap();
    let f = swarm::prepare(with).unwrap().fly(&FlightOptions::default());
    let s = &f.summary;
    // THEN with shared rows and the right-hand rule they pass: no contact, both at their goals,
    // the bodies' bounding spheres d_s apart at the closest
    assert_eq!(s.vehicle_contacts, 0, "{s:?}");
    assert_eq!(s.reached_goal, 2, "{s:?}");
    assert_eq!(s.deadlocked_at_end, 0);
    assert!(s.min_separation_m > 0.0, "{}", s.min_separation_m);
    // The right-hand rule: both deflect to their right, so `a` (flying +x) passes at y < 0.
    let a_min_y = f.flights[0]
        .log
        .iter()
        .map(|r| r.position.y)
        .fold(f64::INFINITY, f64::min);
    assert!(a_min_y < -0.1, "{a_min_y}");
    // WITHOUT the right-hand rule the filter alone stalls them face to face (the deadlock)
    let stall = scene::parse(
        &pair("vrf+cbf", 0.0),
        "pair.toml",
        &["fleet.right_hand.enabled=false".into()],
    )
    .unwrap();
    let g = swarm::prepare(stall)
        .unwrap()
        .fly(&FlightOptions::summary_only());
    assert_eq!(g.summary.vehicle_contacts, 0, "{:?}", g.summary);
    assert!(g.summary.deadlocks >= 1, "{:?}", g.summary);
    assert!(g.summary.reached_goal < 2, "{:?}", g.summary);
    // held face to face by their filters, slowly and without contact: blocked, not diverged
    assert_eq!(
        g.summary.outcome,
        quadnav::sim::Outcome::Blocked,
        "{:?}",
        g.summary
    );
    // WITHOUT any rule or filter (`imp`: no repulsion) they fly into each other
    let blind = scene::parse(
        &pair("imp", 0.0),
        "pair.toml",
        &["fleet.right_hand.enabled=false".into()],
    )
    .unwrap();
    let h = swarm::prepare(blind)
        .unwrap()
        .fly(&FlightOptions::summary_only());
    assert!(h.summary.vehicle_contacts >= 1, "{:?}", h.summary);
    assert_eq!(h.summary.pair_contacts[0].a, 0);
    assert!(h.summary.pair_contacts[0].min_distance_m <= 0.0);
}

#[test]
fn every_filtered_vehicle_has_its_truth_monitor_exact_or_noisy() {
    // GIVEN the head-on pair behind the filter, with exact and with noisy, late sensing
    for sets in [
        vec![],
        vec![
            "sensing.latency_s=0.02".to_string(),
            "sensing.position_noise_m=0.01".to_string(),
        ],
    ] {
        let fleet = scene::parse(&pair("vrf+cbf", 0.0), "pair.toml", &sets).unwrap();
        // WHEN flown (each vehicle senses the other, an index past the world's obstacles)
        let f = swarm::prepare(fleet)
            .unwrap()
            .fly(&FlightOptions::summary_only());
        // THEN each vehicle's summary carries its monitor's figures, the fleet sums the breaches
        let exact = sets.is_empty();
        let mut breaches = 0;
        for v in &f.flights {
            let s = &v.summary;
            assert!(s.inside_envelope.is_some(), "{sets:?}: {s:?}");
            if !exact {
                assert_eq!(s.envelope_exit, Some(quadnav::sim::EnvelopeExit::Sensing));
            }
            assert!(s.entry_speed_limit_mps.is_some_and(|l| l > 0.0));
            assert!(s.max_closing_speed_mps.is_some_and(|w| w > 0.0));
            breaches += s.guarantee_breaches;
        }
        assert_eq!(f.summary.guarantee_breaches, breaches);
        // no world obstacles: no obstacle breach, and no contact between the two
        assert_eq!(breaches, 0, "{sets:?}: {:?}", f.summary);
        assert_eq!(f.summary.vehicle_contacts, 0, "{sets:?}: {:?}", f.summary);
    }
}

#[test]
fn a_swap_of_eight_with_the_filter_has_no_contact_and_ends_at_the_goals() {
    for seed in [1, 2] {
        let p = Params::parse(SwarmFamily::Swap, &["swap.n=8".into()]).unwrap();
        let f = generate(&p, seed, "vrf+cbf").unwrap();
        let s = swarm::prepare(f)
            .unwrap()
            .fly(&FlightOptions::summary_only())
            .summary;
        assert_eq!(
            s.vehicle_contacts + s.obstacle_contacts,
            0,
            "seed {seed}: {s:?}"
        );
        assert_eq!(s.reached_goal, 8, "seed {seed}: {s:?}");
        assert!(s.min_separation_m > 0.0);
    }
}

#[test]
fn the_fleet_is_deterministic_whatever_the_threads() {
    let p = Params::parse(SwarmFamily::RandomPairs, &["random_pairs.n=6".into()]).unwrap();
    let f = swarm::prepare(generate(&p, 3, "vrf+cbf").unwrap()).unwrap();
    let a = f.fly(&FlightOptions::summary_only()).summary;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| f.fly(&FlightOptions::summary_only()).summary);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

#[test]
fn the_families_draw_what_they_say() {
    // swap: goals across the circle; flow: two streams of n; random pairs: spacing kept.
    let swap = generate(
        &Params::parse(
            SwarmFamily::Swap,
            &["swap.n=16".into(), "swap.jitter_m=0".into()],
        )
        .unwrap(),
        4,
        "vrf+cbf",
    )
    .unwrap();
    for v in &swap.vehicles {
        assert!((v.start + v.goal).truncate().length() < 1e-3);
    }
    let flow = generate(
        &Params::parse(SwarmFamily::Flow, &["flow.n=5".into()]).unwrap(),
        4,
        "vrf",
    )
    .unwrap();
    assert_eq!(flow.vehicles.len(), 10);
    let door = generate(
        &Params::parse(SwarmFamily::Flow, &["flow.door_m=1.5".into()]).unwrap(),
        4,
        "vrf",
    )
    .unwrap();
    assert_eq!(door.scene.world.obstacles.len(), 2);
    let rp = generate(
        &Params::parse(SwarmFamily::RandomPairs, &[]).unwrap(),
        9,
        "vrf",
    )
    .unwrap();
    for (i, a) in rp.vehicles.iter().enumerate() {
        for b in &rp.vehicles[i + 1..] {
            assert!((a.start - b.start).truncate().length() >= 1.0 - 1e-3);
        }
    }
    // The text form reads back into the same scene.
    let again = scene::parse(&swap.to_toml().unwrap(), "swap.toml", &[]).unwrap();
    assert_eq!(again.vehicles.len(), 16);
    assert_eq!(again.vehicles[3].start, swap.vehicles[3].start);
    assert_eq!(again.vehicles[3].duration, swap.vehicles[3].duration);
}

#[test]
fn bad_fleet_files_name_the_field_and_what_is_allowed() {
    let err = |text: &str, o: &[&str]| {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        scene::parse(text, "f.toml", &o).unwrap_err().to_string()
    };
    let base = pair("vrf+cbf", 0.0);
    let e = err(&base, &["vehicle.1.start=[-2.5, 0.1, 1.5]"]);
    assert!(
        e.contains("vehicle[1].start") && e.contains("bounding radii"),
        "{e}"
    );
    let e = err(&base, &["vehicle.0.controller=fast"]);
    assert!(
        e.contains("vehicle[0].controller") && e.contains("allowed"),
        "{e}"
    );
    let e = err(&base, &["vehicle.0.wings=2"]);
    assert!(e.contains("vehicle[0].wings") && e.contains("mass"), "{e}");
    let e = err(&base, &["vehicle.1.goal=[9, 0, 1]"]);
    assert!(e.contains("vehicle[1].goal") && e.contains("bounds"), "{e}");
    let e = err(&base, &["fleet.responsibility=0"]);
    assert!(
        e.contains("fleet.responsibility") && e.contains("(0, 1]"),
        "{e}"
    );
    for bad in ["0", "-1", "nan", "1e5"] {
        for field in [
            "fleet.pair_braking_mps2",
            "fleet.pair_approach_rate_per_s",
            "fleet.pair_rate_per_s",
        ] {
            let e = err(&base, &[&format!("{field}={bad}")]);
            assert!(e.contains(field) && e.contains("(0, 1e4)"), "{e}");
        }
    }
    for bad in ["-0.1", "11", "nan"] {
        let e = err(&base, &[&format!("fleet.pair_margin_m={bad}")]);
        assert!(
            e.contains("fleet.pair_margin_m") && e.contains("[0, 10]"),
            "{e}"
        );
    }
    let e = err(&base, &["fleet.pair_rows_yield_first=2"]);
    assert!(e.contains("fleet.pair_rows_yield_first"), "{e}");
    let e = err(&base, &["fleet.pair_barrier=quadratic"]);
    assert!(
        e.contains("pair_barrier") && e.contains("braking") && e.contains("exponential"),
        "{e}"
    );
    let e = err(&base, &["vehicle.1.name=a"]);
    assert!(e.contains("vehicle[1].name"), "{e}");
    let e = err(&base, &["vehicle.0.mass=-1"]);
    assert!(e.contains("vehicle[0].mass"), "{e}");
    let e = err(&base, &["replan.enabled=true"]);
    assert!(e.contains("replan.enabled"), "{e}");
    let e = err(&base, &["fleet.nope=1"]);
    assert!(e.contains("fleet"), "{e}");
    let e = Params::parse(SwarmFamily::Swap, &["swap.n=1".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("swap.n=1") && e.contains("[2, 1024]"), "{e}");
}

#[test]
fn crowded_swaps_of_64_that_touched_with_the_bare_pair_rows_are_clean_with_the_margin_and_yielding()
{
    // GIVEN two swaps of 64 of the campaign of seed 1 (scenes 101 and 90) that, with the pair
    // rows as they were (no pair margin, every row relaxed alike when the QP has no solution,
    // γ = 2 s⁻¹), had a vehicle contact 39 mm deep and 5 ground contacts
    let p = Params::parse(SwarmFamily::Swap, &["swap.n=64".into()]).unwrap();
    let fly = |scene: u64, o: &[&str]| {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        let seed = quadnav::generate::sub_seed(1, scene);
        let f = generate_with(&p, seed, "vrf+cbf", &o).unwrap();
        swarm::prepare(f)
            .unwrap()
            .fly(&FlightOptions::summary_only())
            .summary
    };
    let bare = [
        "fleet.pair_margin_m=0",
        "fleet.pair_rows_yield_first=false",
        "fleet.pair_rate_per_s=2",
    ];
    let before = fly(101, &bare);
    assert!(before.vehicle_contacts > 0, "{before:?}");
    let before = fly(90, &bare);
    assert!(before.ground_contacts > 0, "{before:?}");
    // WHEN flown with the defaults (a 0.1 m pair margin, the pair rows yielding first, γ = 3)
    // THEN neither has any contact, and every vehicle ends at its goal
    for scene in [101, 90] {
        let s = fly(scene, &[]);
        assert_eq!(
            s.vehicle_contacts + s.ground_contacts + s.obstacle_contacts,
            0,
            "scene {scene}: {s:?}"
        );
        assert_eq!(s.reached_goal, 64, "scene {scene}: {s:?}");
        assert!(s.min_separation_m > 0.0, "scene {scene}: {s:?}");
    }
}
