//! `windows`: 1–3 walls across the route (x), each with one rectangular hole at a random
//! lateral position and height; the walls fill the workspace, so the route threads the holes.

use super::{base_spec, mm, mm3, Draw, Drawn, ParamDef, Reject};
use crate::scene::spec::ObstacleSpec;

/// Parameters of `windows`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "walls_min",
        unit: "count",
        default: 1.0,
        min: 1.0,
        max: 3.0,
        integer: true,
        doc: "fewest walls",
    },
    ParamDef {
        name: "walls_max",
        unit: "count",
        default: 3.0,
        min: 1.0,
        max: 3.0,
        integer: true,
        doc: "most walls",
    },
    ParamDef {
        name: "hole_min",
        unit: "m",
        default: 1.0,
        min: 0.5,
        max: 3.0,
        integer: false,
        doc: "passage: smallest hole width and height",
    },
    ParamDef {
        name: "hole_max",
        unit: "m",
        default: 1.6,
        min: 0.5,
        max: 3.0,
        integer: false,
        doc: "largest hole width and height",
    },
    ParamDef {
        name: "spacing",
        unit: "m",
        default: 3.0,
        min: 1.5,
        max: 10.0,
        integer: false,
        doc: "distance between consecutive walls",
    },
    ParamDef {
        name: "width",
        unit: "m",
        default: 6.0,
        min: 3.0,
        max: 20.0,
        integer: false,
        doc: "width of the workspace across the route (y)",
    },
    ParamDef {
        name: "height",
        unit: "m",
        default: 3.5,
        min: 2.5,
        max: 10.0,
        integer: false,
        doc: "wall height, also the top of the workspace",
    },
    ParamDef {
        name: "thickness",
        unit: "m",
        default: 0.3,
        min: 0.05,
        max: 1.0,
        integer: false,
        doc: "wall thickness",
    },
];

/// Draws one set of windows.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let n = d.int(d.n("walls_min"), d.n("walls_max"));
    let (wid, h, t, gap) = (
        d.p("width"),
        d.p("height"),
        d.p("thickness"),
        d.p("spacing"),
    );
    let len = 3.0 + (n as f64 - 1.0) * gap + 3.0;
    let mut walls = Vec::new();
    let mut what = Vec::new();
    for i in 0..n {
        let x = 3.0 + i as f64 * gap;
        let hw = d.uniform(d.p("hole_min"), d.p("hole_max"));
        let hh = d.uniform(d.p("hole_min"), d.p("hole_max"));
        // Hole centre: strictly inside the wall's face along y, its bottom at least 0.3 m up.
        let yc = d.uniform(hw / 2.0 + 0.3, wid - hw / 2.0 - 0.3);
        let zc = d.uniform(hh / 2.0 + 0.3, (h - hh / 2.0 - 0.3).max(hh / 2.0 + 0.3));
        if zc + hh / 2.0 > h {
            return Err(Reject("the hole does not fit in the wall".into()));
        }
        what.push(format!("{hw:.2} x {hh:.2} m at y {yc:.2}, z {zc:.2}"));
        // The box spans y from -0.5 to wid + 0.5, centred at wid / 2.
        walls.push(ObstacleSpec {
            name: Some(format!("wall-{i}")),
            shape: "box_with_hole".into(),
            center: Some(mm3([x, wid / 2.0, h / 2.0])),
            size: Some(mm3([t, wid + 1.0, h])),
            hole_size: Some([mm(hw), mm(hh)]),
            hole_center: Some([mm(yc - wid / 2.0), mm(zc - h / 2.0)]),
            ..ObstacleSpec::default()
        });
    }
    let start = [0.8, d.uniform(0.8, wid - 0.8), 0.02];
    let goal = [
        len - 0.8,
        d.uniform(0.8, wid - 0.8),
        d.uniform(0.8, 2.0f64.min(h - 0.5)),
    ];
    let route = (len - 1.6) * 1.3;
    let mut spec = base_spec(
        d,
        ([0.0, 0.0, 0.0], [len, wid, h]),
        start,
        goal,
        route,
        planner_seed,
    );
    spec.obstacles = walls;
    Ok(Drawn {
        what: format!("{n} wall(s), holes {}", what.join("; ")),
        spec,
    })
}
