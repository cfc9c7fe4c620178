//! `clutter`: a room the planner knows only by its size, full of boxes and posts it does not
//! know; with probability `mesh` each is written as a triangle mesh. Every two obstacles are
//! at least the body width plus twice the margin apart, and none is within 1.2 m of the start
//! or the goal, so the room is passable for a vehicle that avoids what it sees.

use super::{base_spec, boxed, cylinder, mm3, unknown, Draw, Drawn, ParamDef, Reject};
use crate::scene::spec::ObstacleSpec;

/// Parameters of `clutter`.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "count_min",
        unit: "count",
        default: 6.0,
        min: 1.0,
        max: 40.0,
        integer: true,
        doc: "fewest obstacles",
    },
    ParamDef {
        name: "count_max",
        unit: "count",
        default: 14.0,
        min: 1.0,
        max: 40.0,
        integer: true,
        doc: "most obstacles",
    },
    ParamDef {
        name: "mesh",
        unit: "probability",
        default: 0.5,
        min: 0.0,
        max: 1.0,
        integer: false,
        doc: "chance that a box is written as a triangle mesh (12 triangles) instead of a box",
    },
];

/// A box as an inline mesh obstacle (12 triangles), the same solid as [`boxed`].
fn mesh_box(name: &str, center: [f64; 3], size: [f64; 3]) -> ObstacleSpec {
    let (c, s) = (mm3(center), mm3(size));
    let (v, t) = crate::world::mesh::box_triangles(
        crate::math::Vec3::ZERO,
        crate::math::Vec3::from_array(s) * 0.5,
        0.0,
    );
    ObstacleSpec {
        name: Some(name.to_string()),
        shape: "mesh".into(),
        center: Some(c),
        vertices: Some(v.iter().map(|p| mm3(p.to_array())).collect()),
        triangles: Some(t.iter().map(|k| k.map(u64::from)).collect()),
        ..ObstacleSpec::default()
    }
}

/// Draws one room.
pub(super) fn draw(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    let (len, wid, h) = (d.uniform(8.0, 11.0), d.uniform(5.0, 7.0), 2.5);
    let n = d.int(d.n("count_min"), d.n("count_max"));
    let start = [0.6, d.uniform(1.0, wid - 1.0), 1.0];
    let goal = [len - 0.6, d.uniform(1.0, wid - 1.0), 1.0];
    let passage = d.passage();
    // Footprints as circles (centre, radius) for the spacing rule.
    let mut placed: Vec<([f64; 2], f64)> = Vec::new();
    let mut obstacles = Vec::new();
    let mut meshes = 0;
    let mut tries = 0;
    while placed.len() < n {
        tries += 1;
        if tries > 400 {
            return Err(Reject(format!("placed {} of {n} obstacles", placed.len())));
        }
        let post = d.chance(0.3);
        let (sx, sy) = if post {
            let r = d.uniform(0.1, 0.3);
            (2.0 * r, 2.0 * r)
        } else {
            (d.uniform(0.3, 1.0), d.uniform(0.3, 1.0))
        };
        let r = 0.5 * (sx * sx + sy * sy).sqrt();
        let c = [d.uniform(1.5, len - 1.5), d.uniform(0.2 + r, wid - 0.2 - r)];
        let far = |p: [f64; 3]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() - r > 1.2;
        if !far(start) || !far(goal) {
            continue;
        }
        if placed.iter().any(|(q, rq)| {
            ((q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2)).sqrt() - rq - r < passage + 0.05
        }) {
            continue;
        }
        let name = format!("clutter-{}", placed.len());
        let height = d.uniform(0.8, h);
        let ob = if post {
            cylinder(&name, c[0], c[1], sx / 2.0, height)
        } else if d.chance(d.p("mesh")) {
            meshes += 1;
            mesh_box(&name, [c[0], c[1], height / 2.0], [sx, sy, height])
        } else {
            boxed(&name, [c[0], c[1], height / 2.0], [sx, sy, height], 0.0)
        };
        obstacles.push(unknown(ob, None));
        placed.push((c, r));
    }
    let mut spec = base_spec(
        d,
        ([0.0, 0.0, 0.0], [len, wid, h]),
        start,
        goal,
        (len - 1.2) * 1.2,
        planner_seed,
    );
    spec.obstacles = obstacles;
    spec.controllers = vec!["vrf+cbf".into()];
    Ok(Drawn {
        what: format!("{n} unknown obstacles ({meshes} as meshes) in a {len:.1} x {wid:.1} m room"),
        spec,
    })
}
