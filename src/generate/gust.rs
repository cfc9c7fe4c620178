//! `gust`: a facade (a long wall the planner knows) beside the route and 1–3 disturbance
//! windows: real external forces `f_e` pushing the vehicle towards the facade (within ±20° of
//! its normal), of random strength, start and length. Poles stand on the other side.

use super::{base_spec, boxed, cylinder, disturbance, Draw, Drawn, ParamDef, Reject};

/// Parameters of `gust`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "gusts_min",
        unit: "count",
        default: 1.0,
        min: 1.0,
        max: 3.0,
        integer: true,
        doc: "fewest disturbance windows",
    },
    ParamDef {
        name: "gusts_max",
        unit: "count",
        default: 3.0,
        min: 1.0,
        max: 3.0,
        integer: true,
        doc: "most disturbance windows",
    },
    ParamDef {
        name: "force_min",
        unit: "N",
        default: 0.5,
        min: 0.0,
        max: 10.0,
        integer: false,
        doc: "weakest gust (horizontal force on the vehicle)",
    },
    ParamDef {
        name: "force_max",
        unit: "N",
        default: 2.0,
        min: 0.0,
        max: 10.0,
        integer: false,
        doc: "strongest gust",
    },
    ParamDef {
        name: "gust_time_min",
        unit: "s",
        default: 0.5,
        min: 0.05,
        max: 10.0,
        integer: false,
        doc: "shortest gust",
    },
    ParamDef {
        name: "gust_time_max",
        unit: "s",
        default: 2.0,
        min: 0.05,
        max: 10.0,
        integer: false,
        doc: "longest gust",
    },
    ParamDef {
        name: "facade_min",
        unit: "m",
        default: 0.9,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "passage: smallest distance from the route line to the facade",
    },
    ParamDef {
        name: "facade_max",
        unit: "m",
        default: 1.6,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "largest distance from the route line to the facade",
    },
    ParamDef {
        name: "poles",
        unit: "count",
        default: 2.0,
        min: 0.0,
        max: 8.0,
        integer: true,
        doc: "poles on the other side of the route",
    },
    ParamDef {
        name: "length",
        unit: "m",
        default: 14.0,
        min: 6.0,
        max: 40.0,
        integer: false,
        doc: "length of the route (x)",
    },
];

/// Draws one gust scene.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let (len, wid, h) = (d.p("length"), 8.0, 4.0);
    let y0 = wid / 2.0;
    let side = d.sign(); // +1: facade at larger y
    let dist = d.uniform(d.p("facade_min"), d.p("facade_max"));
    let start = [0.8, y0, 0.02];
    let goal = [len - 0.8, y0 + d.uniform(-0.2, 0.2), d.uniform(1.0, 2.0)];
    let route = len - 1.6 + 0.5;
    let mut spec = base_spec(
        d,
        ([0.0, 0.0, 0.0], [len, wid, h]),
        start,
        goal,
        route,
        planner_seed,
    );
    let t_d = spec.duration;
    spec.obstacles.push(boxed(
        "facade",
        [len / 2.0, y0 + side * (dist + 0.15), h / 2.0],
        [len + 1.0, 0.3, h],
        0.0,
    ));
    for p in 0..d.n("poles") {
        let x = d.uniform(2.0, len - 2.0);
        let y = y0 - side * d.uniform(d.passage() + 0.3, 2.5);
        spec.obstacles.push(cylinder(
            &format!("pole-{p}"),
            x,
            y,
            d.uniform(0.08, 0.2),
            h,
        ));
    }
    let n = d.int(d.n("gusts_min"), d.n("gusts_max"));
    let mut what = Vec::new();
    for _ in 0..n {
        let f = d.uniform(d.p("force_min"), d.p("force_max"));
        let a = (90.0 * side + d.uniform(-20.0, 20.0)).to_radians();
        let t0 = d.uniform(0.15 * t_d, 0.85 * t_d);
        let dt = d.uniform(d.p("gust_time_min"), d.p("gust_time_max"));
        spec.disturbances
            .push(disturbance(t0, t0 + dt, [f * a.cos(), f * a.sin(), 0.0]));
        what.push(format!("{f:.2} N for {dt:.1} s at {t0:.1} s"));
    }
    if n == 0 {
        return Err(Reject("no gust".into()));
    }
    Ok(Drawn {
        what: format!(
            "facade {dist:.2} m beside the route, {n} gust(s): {}",
            what.join("; ")
        ),
        spec,
    })
}
