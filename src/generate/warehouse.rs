//! `warehouse`: racks along x with aisles between them, pallets by the racks that the planner
//! knows, and crates that it does **not** know (`known = false`) standing in the aisle of the
//! route, on or next to where the planned path goes. Start on the ground before the racks at
//! the entry of an aisle, goal in the air beyond them, in the same aisle or another one.

use super::{base_spec, boxed, unknown, Draw, Drawn, ParamDef, Reject};

/// Parameters of `warehouse`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "racks_min",
        unit: "count",
        default: 2.0,
        min: 2.0,
        max: 6.0,
        integer: true,
        doc: "fewest racks",
    },
    ParamDef {
        name: "racks_max",
        unit: "count",
        default: 4.0,
        min: 2.0,
        max: 6.0,
        integer: true,
        doc: "most racks",
    },
    ParamDef {
        name: "aisle_min",
        unit: "m",
        default: 1.4,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "passage: narrowest aisle beside the pallets",
    },
    ParamDef {
        name: "aisle_max",
        unit: "m",
        default: 2.2,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "widest aisle",
    },
    ParamDef {
        name: "rack_length_min",
        unit: "m",
        default: 8.0,
        min: 3.0,
        max: 40.0,
        integer: false,
        doc: "shortest rack",
    },
    ParamDef {
        name: "rack_length_max",
        unit: "m",
        default: 14.0,
        min: 3.0,
        max: 40.0,
        integer: false,
        doc: "longest rack",
    },
    ParamDef {
        name: "rack_height",
        unit: "m",
        default: 3.0,
        min: 2.0,
        max: 10.0,
        integer: false,
        doc: "rack height, also the top of the workspace",
    },
    ParamDef {
        name: "pallets",
        unit: "count",
        default: 3.0,
        min: 0.0,
        max: 12.0,
        integer: true,
        doc: "pallets (known) along the racks",
    },
    ParamDef {
        name: "crates_min",
        unit: "count",
        default: 1.0,
        min: 0.0,
        max: 4.0,
        integer: true,
        doc: "fewest crates unknown to the planner on the route's aisle",
    },
    ParamDef {
        name: "crates_max",
        unit: "count",
        default: 2.0,
        min: 0.0,
        max: 4.0,
        integer: true,
        doc: "most crates unknown to the planner",
    },
    ParamDef {
        name: "crate_offset",
        unit: "m",
        default: 0.35,
        min: 0.0,
        max: 2.0,
        integer: false,
        doc: "largest lateral offset of an unknown crate from the aisle's centre line",
    },
];

const DEPTH: f64 = 1.0; // rack depth (m)

/// Draws one warehouse.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let racks = d.int(d.n("racks_min"), d.n("racks_max"));
    let rl = d.uniform(d.p("rack_length_min"), d.p("rack_length_max"));
    let h = d.p("rack_height");
    let x0 = 2.0; // racks start here (m)
    let len = x0 + rl + 2.0;
    // Aisles: one outer strip (1.2 m), then rack, aisle, rack, …, rack, outer strip.
    let mut y = 1.2;
    let mut rack_y = Vec::new();
    let mut aisles = Vec::new(); // (centre, width)
    for k in 0..racks {
        rack_y.push(y + DEPTH / 2.0);
        y += DEPTH;
        if k + 1 < racks {
            let a = d.uniform(d.p("aisle_min"), d.p("aisle_max"));
            aisles.push((y + a / 2.0, a));
            y += a;
        }
    }
    let wid = y + 1.2;
    let mut spec_obs = Vec::new();
    for (k, &ry) in rack_y.iter().enumerate() {
        spec_obs.push(boxed(
            &format!("rack-{k}"),
            [x0 + rl / 2.0, ry, h / 2.0],
            [rl, DEPTH, h],
            0.0,
        ));
    }
    // Known pallets against a rack face, never narrowing an aisle below the passage.
    let passage = d.passage();
    for p in 0..d.n("pallets") {
        let a = d.int(0, aisles.len() - 1);
        let (ac, aw) = aisles[a];
        let room = (aw - passage).max(0.0);
        let depth = d.uniform(0.4, 0.8).min(room);
        if depth < 0.1 {
            continue;
        }
        let side = d.sign();
        let yc = ac + side * (aw / 2.0 - depth / 2.0);
        let x = d.uniform(x0 + 0.8, x0 + rl - 0.8);
        let ph = d.uniform(0.15, 0.6);
        spec_obs.push(boxed(
            &format!("pallet-{p}"),
            [x, yc, ph / 2.0],
            [1.2, depth, ph],
            0.0,
        ));
    }
    let route_aisle = d.int(0, aisles.len() - 1);
    let goal_aisle = if d.chance(0.6) {
        route_aisle
    } else {
        d.int(0, aisles.len() - 1)
    };
    let (ac, _) = aisles[route_aisle];
    let (gc, _) = aisles[goal_aisle];
    let start = [0.8, ac + d.uniform(-0.2, 0.2), 0.02];
    let goal = [
        len - 0.8,
        gc + d.uniform(-0.2, 0.2),
        d.uniform(1.0, 2.0f64.min(h - 0.5)),
    ];
    // Unknown crates in the route's aisle, at least 2 m from the rack ends.
    let n_crates = d.int(d.n("crates_min"), d.n("crates_max"));
    let mut crates = Vec::new();
    for c in 0..n_crates {
        let s = d.uniform(0.4, 0.8);
        let ch = d.uniform(0.8, 2.2);
        let x = d.uniform(x0 + 2.0, x0 + rl - 2.0);
        let yc = ac + d.uniform(-d.p("crate_offset"), d.p("crate_offset"));
        if crates
            .iter()
            .any(|&(cx, cy): &(f64, f64)| (cx - x).abs() < 1.0 && (cy - yc).abs() < 1.0)
        {
            continue;
        }
        crates.push((x, yc));
        spec_obs.push(unknown(
            boxed(&format!("crate-{c}"), [x, yc, ch / 2.0], [s, s, ch], 0.0),
            None,
        ));
    }
    if n_crates > 0 && crates.is_empty() {
        return Err(Reject("no crate fitted".into()));
    }
    let route = (len - 1.6) + (gc - ac).abs() * 2.0 + 2.0;
    let mut spec = base_spec(
        d,
        ([0.0, 0.0, 0.0], [len, wid, h]),
        start,
        goal,
        route,
        planner_seed,
    );
    spec.obstacles = spec_obs;
    Ok(Drawn {
        what: format!(
            "{racks} racks of {rl:.1} m, route in aisle {route_aisle} to aisle {goal_aisle}, {} unknown crate(s)",
            crates.len()
        ),
        spec,
    })
}
