//! The summary-only flight skips the exact η_min where it cannot change the summary; it must
//! give the logged flight's summary bit for bit for every controller, scene and seed tried.
//! The contacts-only flight (the vector environment's) skips it wherever it cannot be a
//! contact: the same summary but for the smallest η_min, then only a lower bound.

use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::scene;
use quadnav::sim::FlightOptions;

#[test]
fn given_every_controller_scene_and_seeds_1_to_3_then_the_summary_only_flight_matches_bit_for_bit()
{
    for (name, _) in scene::BUILTIN {
        for seed in 1..=3u64 {
            // GIVEN a built-in scene planned with the seed
            let s = scene::load(name, &[format!("planner.seed={seed}")]).expect("built-in");
            let p = prepare(s).expect("plans");
            for kind in ControllerKind::ALL {
                // WHEN flown with the log and summary-only
                let logged = p.fly(kind).summary;
                let lean = p
                    .fly_with_options(kind, &FlightOptions::summary_only())
                    .summary;
                // THEN the summaries agree, the η_min figures to the bit
                let what = format!("{name} seed {seed} {kind}");
                assert_eq!(lean, logged, "{what}");
                assert_eq!(
                    lean.min_eta_min_m.to_bits(),
                    logged.min_eta_min_m.to_bits(),
                    "{what}"
                );
                assert_eq!(lean.contacts, logged.contacts, "{what}");
                assert_eq!(lean.contact_obstacles, logged.contact_obstacles, "{what}");
            }
        }
    }
}

#[test]
fn given_every_controller_scene_and_seeds_1_to_3_then_the_contacts_only_flight_has_the_same_contacts(
) {
    for (name, _) in scene::BUILTIN {
        for seed in 1..=3u64 {
            // GIVEN a built-in scene planned with the seed
            let s = scene::load(name, &[format!("planner.seed={seed}")]).expect("built-in");
            let p = prepare(s).expect("plans");
            for kind in ControllerKind::ALL {
                // WHEN flown with the log and with the exact η_min only where it may be a contact
                let logged = p.fly(kind).summary;
                let mut lean = p
                    .fly_with_options(kind, &FlightOptions::contacts_only())
                    .summary;
                // THEN the smallest η_min is a lower bound, exact when it is a contact
                let what = format!("{name} seed {seed} {kind}");
                assert!(lean.min_eta_min_m <= logged.min_eta_min_m, "{what}");
                if logged.min_eta_min_m <= 0.0 {
                    assert_eq!(
                        lean.min_eta_min_m.to_bits(),
                        logged.min_eta_min_m.to_bits(),
                        "{what}"
                    );
                }
                // AND everything else agrees bit for bit: contacts, their obstacles, the
                // monitor's figures, the outcome
                lean.min_eta_min_m = logged.min_eta_min_m;
                assert_eq!(lean, logged, "{what}");
            }
        }
    }
}
