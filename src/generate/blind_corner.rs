//! `blind_corner`: an L-shaped corridor the planner knows, and just past its corner, hidden by
//! the inner wall until the vehicle turns, a crate or a standing person it does not know. The
//! crate stands against one wall of the second leg and leaves a passage of at least the body
//! width plus twice the margin beside it, `sight` metres or more past the corner, so a vehicle
//! that can stop within what it sees avoids it.

use super::{base_spec, boxed, cylinder, mm, unknown, Draw, Drawn, ParamDef, Reject};

/// Parameters of `blind_corner`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "width_min",
        unit: "m",
        default: 1.6,
        min: 1.4,
        max: 4.0,
        integer: false,
        doc: "narrowest corridor",
    },
    ParamDef {
        name: "width_max",
        unit: "m",
        default: 2.4,
        min: 1.4,
        max: 4.0,
        integer: false,
        doc: "widest corridor",
    },
    ParamDef {
        name: "sight",
        unit: "m",
        default: 0.8,
        min: 0.3,
        max: 3.0,
        integer: false,
        doc: "least distance from the corner to the hidden obstacle",
    },
    ParamDef {
        name: "person",
        unit: "probability",
        default: 0.3,
        min: 0.0,
        max: 1.0,
        integer: false,
        doc: "chance that the hidden obstacle is a standing person (a cylinder) instead of a crate",
    },
];

/// Wall thickness (m) and height (m).
pub(super) const WALL: f64 = 0.2;
pub(super) const HEIGHT: f64 = 2.5;

/// Draws one corner.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let w = d.uniform(d.p("width_min"), d.p("width_max"));
    let (l1, l2) = (d.uniform(4.0, 6.0), d.uniform(3.5, 5.0));
    let t = WALL;
    let h = HEIGHT;
    let walls = vec![
        boxed(
            "south",
            [(l1 + w) / 2.0, -t / 2.0, h / 2.0],
            [l1 + w + 2.0 * t, t, h],
            0.0,
        ),
        boxed(
            "inner-north",
            [l1 / 2.0 - t / 2.0, w + t / 2.0, h / 2.0],
            [l1 + t, t, h],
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
            [l1 + w + t / 2.0, (w + l2) / 2.0, h / 2.0],
            [t, w + l2 + 2.0 * t, h],
            0.0,
        ),
        boxed(
            "inner-west",
            [l1 - t / 2.0, w + l2 / 2.0, h / 2.0],
            [t, l2, h],
            0.0,
        ),
        boxed(
            "north",
            [l1 + w / 2.0, w + l2 + t / 2.0, h / 2.0],
            [w + 2.0 * t, t, h],
            0.0,
        ),
    ];
    let passage = d.passage();
    let person = d.chance(d.p("person"));
    // Size across the leg (x) and along it (y).
    let (sx, sy) = if person {
        (0.5, 0.5)
    } else {
        (d.uniform(0.4, 0.8), d.uniform(0.4, 0.8))
    };
    if w - sx < passage + 0.1 {
        return Err(Reject(format!(
            "{sx:.2} m crate leaves no passage in a {w:.2} m corridor"
        )));
    }
    let ahead = d.uniform(d.p("sight"), (d.p("sight") + 1.2).min(l2 - 1.5));
    let yc = w + ahead + sy / 2.0;
    // Against the inner wall (where the planner's path hugs the corner) or the outer one.
    let inner = d.chance(0.7);
    let xc = if inner {
        l1 + sx / 2.0 + 0.02
    } else {
        l1 + w - sx / 2.0 - 0.02
    };
    let hidden = if person {
        unknown(cylinder("person", xc, yc, 0.25, 1.8), None)
    } else {
        let hz = d.uniform(0.6, 1.6);
        unknown(boxed("crate", [xc, yc, hz / 2.0], [sx, sy, hz], 0.0), None)
    };
    let start = [0.8, w / 2.0, 1.0];
    let goal = [l1 + w / 2.0, w + l2 - 0.8, 1.0];
    let route = (l1 + w / 2.0 - 0.8) + (l2 + w / 2.0 - 0.8);
    let mut spec = base_spec(
        d,
        ([-0.3, -0.3, 0.0], [l1 + w + 0.3, w + l2 + 0.3, h]),
        start,
        goal,
        route * 1.1,
        planner_seed,
    );
    spec.obstacles = walls;
    spec.obstacles.push(hidden);
    spec.controllers = vec!["vrf+cbf".into()];
    Ok(Drawn {
        what: format!(
            "corridor {:.2} m, legs {:.1} and {:.1} m, a {} {:.2} m past the corner by the {} wall",
            w,
            l1,
            l2,
            if person { "person" } else { "crate" },
            mm(ahead),
            if inner { "inner" } else { "outer" }
        ),
        spec,
    })
}
