//! `doorway`: a straight corridor the planner knows with a doorway in its side wall; a person
//! it does not know steps out of the doorway into the corridor while the vehicle approaches
//! and stops there, leaving a passage of at least the body width plus twice the margin. The
//! person starts moving when the vehicle (at the reference speed) is `warning` seconds or more
//! from the doorway and stands still 0.8 s before the vehicle would get there.

use super::blind_corner::{HEIGHT, WALL};
use super::{base_spec, boxed, cylinder, mm, unknown, Draw, Drawn, ParamDef, Reject};
use crate::scene::spec::MotionSpec;

/// Parameters of `doorway`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "width_min",
        unit: "m",
        default: 2.4,
        min: 2.0,
        max: 5.0,
        integer: false,
        doc: "narrowest corridor",
    },
    ParamDef {
        name: "width_max",
        unit: "m",
        default: 3.0,
        min: 2.0,
        max: 5.0,
        integer: false,
        doc: "widest corridor",
    },
    ParamDef {
        name: "warning",
        unit: "s",
        default: 2.0,
        min: 1.0,
        max: 6.0,
        integer: false,
        doc: "least time between the person starting to move and the vehicle reaching the door",
    },
    ParamDef {
        name: "walk_speed_max",
        unit: "m/s",
        default: 1.5,
        min: 0.3,
        max: 3.0,
        integer: false,
        doc: "fastest walking speed of the person",
    },
];

/// Person radius (m).
const PERSON: f64 = 0.25;

/// Draws one doorway.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let w = d.uniform(d.p("width_min"), d.p("width_max"));
    let len = d.uniform(8.0, 11.0);
    let xd = d.uniform(4.0, len - 3.0);
    let door = 1.0;
    let (t, h) = (WALL, HEIGHT);
    let mut walls = vec![
        boxed(
            "south",
            [len / 2.0, -t / 2.0, h / 2.0],
            [len + 2.0 * t, t, h],
            0.0,
        ),
        boxed(
            "west",
            [-t / 2.0, w / 2.0, h / 2.0],
            [t, w + 2.0 * t, h],
            0.0,
        ),
        boxed(
            "east",
            [len + t / 2.0, w / 2.0, h / 2.0],
            [t, w + 2.0 * t, h],
            0.0,
        ),
    ];
    let (a, b) = (xd - door / 2.0, xd + door / 2.0);
    walls.push(boxed(
        "north-a",
        [a / 2.0, w + t / 2.0, h / 2.0],
        [a + t, t, h],
        0.0,
    ));
    walls.push(boxed(
        "north-b",
        [(b + len) / 2.0, w + t / 2.0, h / 2.0],
        [len - b + t, t, h],
        0.0,
    ));
    // The room behind the door: three walls.
    let depth = 1.6;
    walls.push(boxed(
        "room-back",
        [xd, w + t + depth + t / 2.0, h / 2.0],
        [door + 2.0, t, h],
        0.0,
    ));
    walls.push(boxed(
        "room-west",
        [
            xd - door / 2.0 - 0.5 - t / 2.0,
            w + t + depth / 2.0,
            h / 2.0,
        ],
        [t, depth, h],
        0.0,
    ));
    walls.push(boxed(
        "room-east",
        [
            xd + door / 2.0 + 0.5 + t / 2.0,
            w + t + depth / 2.0,
            h / 2.0,
        ],
        [t, depth, h],
        0.0,
    ));
    let passage = d.passage();
    // Where the person stops: its far side leaves the passage below it (y from 0).
    let stop_lo = passage + 0.1 + PERSON;
    let stop_hi = w - PERSON - 0.2;
    if stop_hi < stop_lo {
        return Err(Reject(
            "the corridor is too narrow for a passage beside the person".into(),
        ));
    }
    let y_stop = d.uniform(stop_lo, stop_lo.max(w / 2.0 + 0.3).min(stop_hi));
    let y0 = w + t + 0.6;
    let speed = d.p("reference_speed");
    let start = [0.8, w / 2.0, 1.0];
    let goal = [len - 0.8, w / 2.0, 1.0];
    let arrive = (xd - start[0]) / speed;
    let warning = d.uniform(d.p("warning"), d.p("warning") + 1.5);
    let t0 = (arrive - warning).max(0.5);
    let walk = y0 - y_stop;
    let v = walk / (arrive - 0.8 - t0).max(0.1);
    if v > d.p("walk_speed_max") {
        return Err(Reject(format!(
            "the person would have to walk at {v:.2} m/s"
        )));
    }
    let t1 = t0 + walk / v;
    let person = unknown(
        cylinder("person", xd, y0, PERSON, 1.8),
        Some(MotionSpec {
            kind: "linear".into(),
            start_time: Some(mm(t0)),
            end_time: Some(mm(t1)),
            velocity: Some([0.0, mm(-v), 0.0]),
            ..MotionSpec::default()
        }),
    );
    let mut spec = base_spec(
        d,
        ([-0.3, -0.3, 0.0], [len + 0.3, w + t + depth + t + 0.3, h]),
        start,
        goal,
        (len - 1.6) * 1.1,
        planner_seed,
    );
    spec.obstacles = walls;
    spec.obstacles.push(person);
    spec.controllers = vec!["vrf+cbf".into()];
    Ok(Drawn {
        what: format!(
            "corridor {w:.2} m x {len:.1} m, door at x {xd:.2}, a person steps {:.2} m out at {v:.2} m/s from t {t0:.2} s",
            mm(walk - t - 0.6)
        ),
        spec,
    })
}
