//! `corridor`: a walled corridor along a polyline with 1–4 turns (90° or oblique), closed at
//! both ends, random width, optionally under a low ceiling. Start on the ground near one end,
//! goal in the air near the other. Walls are boxes along each side, joined at mitred corners;
//! a corridor that would come back close to itself is redrawn.

use super::{base_spec, boxed, segment_distance, Draw, Drawn, ParamDef, Reject};

/// Parameters of `corridor`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "turns_min",
        unit: "count",
        default: 1.0,
        min: 1.0,
        max: 4.0,
        integer: true,
        doc: "fewest turns",
    },
    ParamDef {
        name: "turns_max",
        unit: "count",
        default: 4.0,
        min: 1.0,
        max: 4.0,
        integer: true,
        doc: "most turns",
    },
    ParamDef {
        name: "width_min",
        unit: "m",
        default: 1.2,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "passage: narrowest corridor width (between wall faces)",
    },
    ParamDef {
        name: "width_max",
        unit: "m",
        default: 2.0,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "widest corridor width",
    },
    ParamDef {
        name: "segment_min",
        unit: "m",
        default: 3.0,
        min: 2.0,
        max: 20.0,
        integer: false,
        doc: "shortest straight stretch between turns",
    },
    ParamDef {
        name: "segment_max",
        unit: "m",
        default: 6.0,
        min: 2.0,
        max: 20.0,
        integer: false,
        doc: "longest straight stretch between turns",
    },
    ParamDef {
        name: "oblique_prob",
        unit: "probability",
        default: 0.5,
        min: 0.0,
        max: 1.0,
        integer: false,
        doc: "chance that a turn is oblique (30-80 deg) rather than 90 deg",
    },
    ParamDef {
        name: "ceiling_prob",
        unit: "probability",
        default: 0.3,
        min: 0.0,
        max: 1.0,
        integer: false,
        doc: "chance of a low ceiling over the corridor",
    },
    ParamDef {
        name: "ceiling_min",
        unit: "m",
        default: 1.6,
        min: 1.2,
        max: 5.0,
        integer: false,
        doc: "lowest ceiling height",
    },
    ParamDef {
        name: "ceiling_max",
        unit: "m",
        default: 2.5,
        min: 1.2,
        max: 5.0,
        integer: false,
        doc: "highest ceiling height",
    },
];

const WALL: f64 = 0.2; // wall thickness (m)
const HEIGHT: f64 = 3.0; // wall height without a ceiling, top of the workspace (m)

/// Draws one corridor.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let turns = d.int(d.n("turns_min"), d.n("turns_max"));
    let w = d.uniform(d.p("width_min"), d.p("width_max"));
    let mut heading = d.uniform(0.0, std::f64::consts::TAU);
    let mut pts = vec![[0.0f64, 0.0f64]];
    let mut turn_desc = Vec::new();
    for s in 0..=turns {
        let l = d.uniform(d.p("segment_min"), d.p("segment_max"));
        let p = pts[s];
        pts.push([p[0] + l * heading.cos(), p[1] + l * heading.sin()]);
        if s < turns {
            let deg = if d.chance(d.p("oblique_prob")) {
                d.uniform(30.0, 80.0)
            } else {
                90.0
            };
            let sign = d.sign();
            turn_desc.push(format!("{:.0}", sign * deg));
            heading += sign * deg.to_radians();
        }
    }
    // No stretch may come close to a non-adjacent one (the walls would cross).
    for i in 0..pts.len() - 1 {
        for j in i + 2..pts.len() - 1 {
            if segment_distance(pts[i], pts[i + 1], pts[j], pts[j + 1]) < w + 3.0 * WALL + 1.0 {
                return Err(Reject("the corridor comes back close to itself".into()));
            }
        }
    }
    let ceiling = if d.chance(d.p("ceiling_prob")) {
        Some(d.uniform(d.p("ceiling_min"), d.p("ceiling_max")))
    } else {
        None
    };
    let top = ceiling.unwrap_or(HEIGHT);
    let wall_h = top + if ceiling.is_some() { WALL } else { 0.0 };
    let n = pts.len() - 1;
    let dir = |i: usize| {
        let (a, b) = (pts[i], pts[i + 1]);
        let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
    };
    let normal = |u: [f64; 2]| [-u[1], u[0]];
    let mut walls = Vec::new();
    for side in [-1.0, 1.0] {
        let off = side * (w / 2.0 + WALL / 2.0);
        // Wall centre line: mitred offset of the polyline.
        let mut m = vec![[
            pts[0][0] + off * normal(dir(0))[0],
            pts[0][1] + off * normal(dir(0))[1],
        ]];
        for (i, p) in pts.iter().enumerate().take(n).skip(1) {
            let (n0, n1) = (normal(dir(i - 1)), normal(dir(i)));
            let k = off / (1.0 + n0[0] * n1[0] + n0[1] * n1[1]);
            m.push([p[0] + k * (n0[0] + n1[0]), p[1] + k * (n0[1] + n1[1])]);
        }
        let nl = normal(dir(n - 1));
        m.push([pts[n][0] + off * nl[0], pts[n][1] + off * nl[1]]);
        for i in 0..n {
            let (a, b) = (m[i], m[i + 1]);
            let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let yaw = (b[1] - a[1]).atan2(b[0] - a[0]).to_degrees();
            walls.push(([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], l + WALL, yaw));
        }
    }
    // End caps.
    for (p, u) in [(pts[0], dir(0)), (pts[n], dir(n - 1))] {
        let s = if p == pts[0] { -1.0 } else { 1.0 };
        let c = [p[0] + s * u[0] * WALL / 2.0, p[1] + s * u[1] * WALL / 2.0];
        walls.push((c, WALL, u[1].atan2(u[0]).to_degrees()));
    }
    // Bounding box of the walls, then shift so that it starts at (0.3, 0.3).
    let reach = w / 2.0 + 2.0 * WALL;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - reach);
            hi[k] = hi[k].max(p[k] + reach);
        }
    }
    let sh = [0.3 - lo[0], 0.3 - lo[1]];
    let at = |p: [f64; 2], z: f64| [p[0] + sh[0], p[1] + sh[1], z];
    let u0 = dir(0);
    let un = dir(n - 1);
    let start = at([pts[0][0] + 0.7 * u0[0], pts[0][1] + 0.7 * u0[1]], 0.02);
    let goal_z = d.uniform(0.8, 2.0f64.min(top - 0.5));
    let goal = at([pts[n][0] - 0.7 * un[0], pts[n][1] - 0.7 * un[1]], goal_z);
    let mut route = 0.0;
    for i in 0..n {
        route += ((pts[i + 1][0] - pts[i][0]).powi(2) + (pts[i + 1][1] - pts[i][1]).powi(2)).sqrt();
    }
    let bounds = (
        [0.0, 0.0, 0.0],
        [hi[0] - lo[0] + 0.6, hi[1] - lo[1] + 0.6, top],
    );
    let mut spec = base_spec(d, bounds, start, goal, route, planner_seed);
    let cap_len = w + 2.0 * WALL;
    for (i, (c, l, yaw)) in walls.iter().enumerate() {
        let is_cap = i >= 2 * n;
        let size = if is_cap {
            [WALL, cap_len, wall_h]
        } else {
            [*l, WALL, wall_h]
        };
        let name = if is_cap {
            format!("end-{}", i - 2 * n)
        } else {
            format!("wall-{i}")
        };
        spec.obstacles
            .push(boxed(&name, at(*c, wall_h / 2.0), size, *yaw));
    }
    if let Some(c) = ceiling {
        spec.obstacles.push(boxed(
            "ceiling",
            [bounds.1[0] / 2.0, bounds.1[1] / 2.0, c + WALL / 2.0],
            [bounds.1[0], bounds.1[1], WALL],
            0.0,
        ));
    }
    Ok(Drawn {
        what: format!(
            "{turns} turn(s) [{}] deg, width {w:.2} m, {}",
            turn_desc.join(", "),
            match ceiling {
                Some(c) => format!("ceiling at {c:.2} m"),
                None => "no ceiling".to_string(),
            }
        ),
        spec,
    })
}
