//! The safe tube of thesis §5.5 for the centre (h of eq. 5.14) and for the body (D_s shrunk by
//! the body's half diagonal ρ): only the body's tube rules out contacts.

use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::scene::Scene;

#[test]
fn in_the_office_the_centre_tube_misses_contacts_and_the_body_tube_is_empty() {
    // GIVEN the office (D_s ≈ 0.21 m for the centre, less than ρ = 0.23 m)
    let mut missed = 0;
    for seed in 1..=5u64 {
        let mut scene = Scene::builtin("office").unwrap();
        scene.planner.seed = seed;
        let prepared = prepare(scene).unwrap();
        let s = prepared.fly(ControllerKind::Se3).summary;
        // THEN D_s − ρ is D_s less the body's half diagonal, and negative here
        assert!(
            (s.d_s_m - s.d_s_body_m - 0.2313).abs() < 1e-3,
            "{}",
            s.d_s_body_m
        );
        assert!(s.d_s_body_m < 0.0);
        // AND h_b < 0 throughout, while se3's contacts often leave h(z) ≥ 0
        assert!(s.time_outside_body_tube_s >= s.flight_time_s - 1e-9);
        if s.contacts > 0 && s.min_cbf_h >= 0.0 {
            missed += 1;
        }
    }
    assert!(missed > 0, "no se3 contact inside the centre's tube");
}

#[test]
fn a_contact_with_a_known_static_obstacle_always_leaves_the_body_tube() {
    // GIVEN outdoor (all obstacles known and static, a 3 N push from 6 to 8 s) planned with a
    // 0.3 m margin, so the body's tube D_s − ρ is not empty
    let mut touched = 0;
    for seed in 1..=3u64 {
        let mut scene = Scene::builtin("outdoor").unwrap();
        scene.planner.seed = seed;
        scene.planner.margin = 0.3;
        let prepared = prepare(scene).unwrap();
        for kind in ControllerKind::ALL {
            let s = prepared.fly(kind).summary;
            assert!(s.d_s_body_m > 0.0, "{}", s.d_s_body_m);
            // THEN every contact is outside the body's tube
            if s.contacts > 0 {
                touched += 1;
                assert!(s.time_outside_body_tube_s > 0.0, "seed {seed} {kind}");
                assert!(s.min_cbf_h_body < 0.0, "seed {seed} {kind}");
            }
            // AND a flight that never leaves it has no contact
            if s.time_outside_body_tube_s == 0.0 {
                assert_eq!(s.contacts, 0, "seed {seed} {kind}");
            }
        }
    }
    // (the push makes contacts, so the first check is not vacuous)
    assert!(touched > 0);
}
