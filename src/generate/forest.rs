//! `forest`: vertical cylinders (trunks) of random radius at a given density in a rectangle;
//! the route crosses it along x, from the ground before the trees to a goal in the air beyond.
//! Every gap between two trunks is at least `gap_min`, so the forest is passable.

use super::{base_spec, cylinder, Draw, Drawn, ParamDef, Reject};

/// Parameters of `forest`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "length",
        unit: "m",
        default: 14.0,
        min: 6.0,
        max: 40.0,
        integer: false,
        doc: "length of the forest along the route (x)",
    },
    ParamDef {
        name: "width",
        unit: "m",
        default: 8.0,
        min: 3.0,
        max: 20.0,
        integer: false,
        doc: "width of the forest across the route (y)",
    },
    ParamDef {
        name: "density",
        unit: "1/m^2",
        default: 0.2,
        min: 0.0,
        max: 0.6,
        integer: false,
        doc: "trunks per square metre of forest (fewer when they do not fit)",
    },
    ParamDef {
        name: "radius_min",
        unit: "m",
        default: 0.1,
        min: 0.05,
        max: 1.0,
        integer: false,
        doc: "smallest trunk radius",
    },
    ParamDef {
        name: "radius_max",
        unit: "m",
        default: 0.4,
        min: 0.05,
        max: 1.0,
        integer: false,
        doc: "largest trunk radius",
    },
    ParamDef {
        name: "gap_min",
        unit: "m",
        default: 1.0,
        min: 0.5,
        max: 5.0,
        integer: false,
        doc: "passage: smallest gap between two trunks' surfaces",
    },
    ParamDef {
        name: "height",
        unit: "m",
        default: 4.0,
        min: 2.0,
        max: 10.0,
        integer: false,
        doc: "trunk height, also the top of the workspace",
    },
];

/// Draws one forest.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let (len, wid, h) = (d.p("length"), d.p("width"), d.p("height"));
    let (r0, r1, gap) = (d.p("radius_min"), d.p("radius_max"), d.p("gap_min"));
    let lead = 2.0; // free strip before and after the trees (m)
    let target = (d.p("density") * len * wid).round() as usize;
    let mut trees: Vec<(f64, f64, f64)> = Vec::with_capacity(target);
    let mut tries = 0;
    while trees.len() < target && tries < 50 * target.max(1) {
        tries += 1;
        let r = d.uniform(r0, r1);
        let x = d.uniform(lead + r, lead + len - r);
        let y = d.uniform(r, wid - r);
        if trees
            .iter()
            .all(|&(tx, ty, tr)| ((tx - x).powi(2) + (ty - y).powi(2)).sqrt() - tr - r >= gap)
        {
            trees.push((x, y, r));
        }
    }
    let start = [0.8, d.uniform(0.8, wid - 0.8), 0.02];
    let goal = [
        len + 2.0 * lead - 0.8,
        d.uniform(0.8, wid - 0.8),
        d.uniform(1.0, 2.0f64.min(h - 0.5)),
    ];
    let route = ((goal[0] - start[0]).powi(2) + (goal[1] - start[1]).powi(2)).sqrt() * 1.15;
    let mut spec = base_spec(
        d,
        ([0.0, 0.0, 0.0], [len + 2.0 * lead, wid, h]),
        start,
        goal,
        route,
        planner_seed,
    );
    spec.obstacles = trees
        .iter()
        .enumerate()
        .map(|(i, &(x, y, r))| cylinder(&format!("tree-{i}"), x, y, r, h))
        .collect();
    if trees.is_empty() && target > 0 {
        return Err(Reject("no trunk fitted".into()));
    }
    Ok(Drawn {
        what: format!(
            "{} trunks of radius {r0}-{r1} m in {len} x {wid} m, gaps >= {gap} m",
            trees.len()
        ),
        spec,
    })
}
