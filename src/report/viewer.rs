//! The interactive 3D viewer of the report pages: every flight of a comparison in one scene,
//! drawn by three.js (0.187.0, MIT, vendored in `src/report/assets/` with its licence and the
//! script that bundles it) and quadnav's `viewer.js`, both inlined into the page so that it works
//! offline from a single file.
//!
//! [`ViewerScene`] is what the page gets: the obstacles to scale (known, unknown, moving with
//! their track), the planned path, start and goal, and per flight its samples every
//! [`ViewerScene::dt`] seconds — positions at full precision (so the vehicle drawn at a sample
//! time is exactly where the CSV says), attitude to 1e-6, the reference point to 0.1 mm, η_min,
//! h(z) and speed — and its contact starts.

use crate::experiment::Prepared;
use crate::math::Vec3;
use crate::record::{controller_color, row_attitude};
use crate::sim::{Flight, LogRow};
use crate::world::Primitive;
use serde::Serialize;
use std::fmt::Write as _;

/// three.js, bundled and minified (see `assets/vendor-three.sh`).
const THREE_JS: &str = include_str!("assets/three-0.187.0.min.js");
/// The viewer itself.
const VIEWER_JS: &str = include_str!("assets/viewer.js");

/// One part of an obstacle, at rest.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ViewerPart {
    /// A box: centre (m), full size along its own axes (m), yaw about z (rad).
    Box {
        /// Centre (m).
        center: [f64; 3],
        /// Full size (m).
        size: [f64; 3],
        /// Yaw (rad).
        yaw: f64,
    },
    /// A sphere: centre and radius (m).
    Sphere {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A vertical cylinder: centre of the axis, radius and height (m).
    Cylinder {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
    /// A triangle mesh: vertices (m, world at rest) and triangles (indices).
    Mesh {
        /// Vertices (m).
        vertices: Vec<[f64; 3]>,
        /// Triangles, counter-clockwise from outside.
        triangles: Vec<[u32; 3]>,
    },
}

/// One obstacle of the viewer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewerObstacle {
    /// Name.
    pub name: String,
    /// Known to the planner.
    pub known: bool,
    /// Moves during the flight.
    pub moving: bool,
    /// Its parts at rest.
    pub parts: Vec<ViewerPart>,
    /// Centre of its bounding box at rest (m).
    pub rest: [f64; 3],
    /// Displacement (m) at each of [`ViewerScene::obstacle_t`] (moving obstacles only).
    pub track: Vec<[f64; 3]>,
}

/// One contact start of a flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewerContact {
    /// Time (s).
    pub t: f64,
    /// Vehicle position (m).
    pub position: [f64; 3],
    /// η_min there (m).
    pub eta_min: f64,
}

/// One flight of the viewer, sampled every [`ViewerScene::dt`] seconds (and at its last row).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewerFlight {
    /// Controller name.
    pub name: String,
    /// Colour (8-bit RGB).
    pub color: [u8; 3],
    /// Outcome (`completed`, …).
    pub outcome: String,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Positions x, y, z per sample (m), the log's values unrounded.
    pub pos: Vec<f64>,
    /// Attitude quaternions x, y, z, w per sample, to 1e-6.
    pub quat: Vec<f64>,
    /// Reference point r_r per sample (m), to 0.1 mm.
    pub r#ref: Vec<f64>,
    /// η_min per sample (m), to 0.1 mm; `null` when not finite.
    pub eta: Vec<Option<f64>>,
    /// h(z) per sample (m²), to 1e-5; `null` when not finite.
    pub h: Vec<Option<f64>>,
    /// Speed per sample (m/s), to 1 mm/s.
    pub speed: Vec<Option<f64>>,
    /// Where each contact episode began.
    pub contacts: Vec<ViewerContact>,
}

/// Workspace bounds (m).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewerBounds {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// Everything the viewer of one comparison shows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewerScene {
    /// Scene name.
    pub scene: String,
    /// Seconds between two samples.
    pub dt: f64,
    /// Longest flight (s): the slider's range.
    pub duration: f64,
    /// Workspace bounds.
    pub bounds: ViewerBounds,
    /// Body box size (m).
    pub body: [f64; 3],
    /// The obstacles.
    pub obstacles: Vec<ViewerObstacle>,
    /// Times (s) of the moving obstacles' track samples.
    pub obstacle_t: Vec<f64>,
    /// The planned path (m).
    pub path: Vec<[f64; 3]>,
    /// Start (m).
    pub start: [f64; 3],
    /// Goal (m).
    pub goal: [f64; 3],
    /// The flights, in comparison order.
    pub flights: Vec<ViewerFlight>,
}

fn round_to(x: f64, step: f64) -> Option<f64> {
    x.is_finite().then(|| (x / step).round() * step)
}

fn arr(v: Vec3) -> [f64; 3] {
    v.to_array()
}

impl ViewerScene {
    /// The viewer of `flights` flown on `prepared`, sampled every `stride` control steps
    /// (at least 1).
    pub fn new(prepared: &Prepared, flights: &[Flight], stride: usize) -> ViewerScene {
        let stride = stride.max(1);
        let scene = &prepared.scene;
        let dt_c = 1.0 / scene.sim.control_rate_hz;
        let duration = flights
            .iter()
            .filter_map(|f| f.log.last().map(|r| r.t))
            .fold(0.0, f64::max);
        let dt = dt_c * stride as f64;
        let n = (duration / dt).ceil() as usize;
        let obstacle_t: Vec<f64> = (0..=n).map(|k| (k as f64 * dt).min(duration)).collect();
        let obstacles = scene
            .world
            .obstacles
            .iter()
            .map(|o| {
                let (lo, hi) = o.aabb();
                let moving = o.motion.is_moving();
                ViewerObstacle {
                    name: o.name.clone(),
                    known: o.known,
                    moving,
                    parts: o.parts().iter().map(part).collect(),
                    rest: arr((lo + hi) * 0.5),
                    track: if moving {
                        obstacle_t
                            .iter()
                            .map(|&t| arr(o.motion.displacement(t)))
                            .collect()
                    } else {
                        Vec::new()
                    },
                }
            })
            .collect();
        ViewerScene {
            scene: scene.name.clone(),
            dt,
            duration,
            bounds: ViewerBounds {
                min: arr(scene.bounds.min),
                max: arr(scene.bounds.max),
            },
            body: arr(scene.vehicle.body_size),
            obstacles,
            obstacle_t,
            path: prepared.plan.path.iter().map(|p| arr(*p)).collect(),
            start: arr(scene.start),
            goal: arr(scene.goal),
            flights: flights.iter().map(|f| flight(f, stride)).collect(),
        }
    }

    /// The data as JSON that is safe inside a `<script>` element (`</` written `<\/`).
    pub fn to_script_json(&self) -> String {
        serde_json::to_string(self)
            .unwrap_or_else(|_| "null".into())
            .replace("</", "<\\/")
    }
}

fn part(p: &Primitive) -> ViewerPart {
    match *p {
        Primitive::Cuboid { center, half, yaw } => ViewerPart::Box {
            center: arr(center),
            size: arr(half * 2.0),
            yaw,
        },
        Primitive::Sphere { center, radius } => ViewerPart::Sphere {
            center: arr(center),
            radius,
        },
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => ViewerPart::Cylinder {
            center: arr(center),
            radius,
            height: 2.0 * half_height,
        },
        Primitive::Mesh(ref m) => ViewerPart::Mesh {
            vertices: m.shape.vertices().iter().map(|v| arr(*v)).collect(),
            triangles: m.shape.indices().to_vec(),
        },
    }
}

/// Whether every value the viewer draws of `r` is finite.
fn drawable(r: &LogRow) -> bool {
    crate::math::finite(r.position)
        && crate::math::finite(r.rpy)
        && crate::math::finite(r.reference)
}

fn flight(f: &Flight, stride: usize) -> ViewerFlight {
    let last = f.log.len().saturating_sub(1);
    let rows: Vec<&LogRow> = f
        .log
        .iter()
        .enumerate()
        .filter(|(k, r)| (k % stride == 0 || *k == last) && drawable(r))
        .map(|(_, r)| r)
        .collect();
    let mut v = ViewerFlight {
        name: f.summary.controller.clone(),
        color: {
            let (r, g, b) = controller_color(&f.summary.controller);
            [r, g, b]
        },
        outcome: f.summary.outcome.name().to_string(),
        t: Vec::with_capacity(rows.len()),
        pos: Vec::with_capacity(3 * rows.len()),
        quat: Vec::with_capacity(4 * rows.len()),
        r#ref: Vec::with_capacity(3 * rows.len()),
        eta: Vec::with_capacity(rows.len()),
        h: Vec::with_capacity(rows.len()),
        speed: Vec::with_capacity(rows.len()),
        contacts: super::contact_starts(&f.log)
            .into_iter()
            .map(|i| {
                let r = &f.log[i];
                ViewerContact {
                    t: r.t,
                    position: arr(r.position),
                    eta_min: r.eta_min,
                }
            })
            .collect(),
    };
    for r in rows {
        v.t.push(r.t);
        v.pos.extend(r.position.to_array());
        let q = row_attitude(r);
        v.quat
            .extend([q.x, q.y, q.z, q.w].map(|c| round_to(c, 1e-6).unwrap_or(0.0)));
        v.r#ref.extend(
            r.reference
                .to_array()
                .map(|c| round_to(c, 1e-4).unwrap_or(0.0)),
        );
        v.eta.push(round_to(r.eta_min, 1e-4));
        v.h.push(round_to(r.cbf_h, 1e-5));
        v.speed.push(round_to(r.velocity.length(), 1e-3));
    }
    v
}

/// The viewer's block for one scene: canvas, controls, the values at the cursor and the data.
pub(crate) fn section(v: &ViewerScene) -> String {
    use super::html::esc;
    let mut o = String::with_capacity(4096);
    let _ = write!(
        o,
        "<div class=\"qn-viewer\" id=\"viewer-{}\" data-scene=\"{}\">\n\
         <canvas class=\"qn-canvas\" width=\"960\" height=\"540\"></canvas>\n\
         <div class=\"qn-controls\"><button class=\"qn-play\" type=\"button\">▶ play</button> \
         <label>speed <select class=\"qn-speed\"><option value=\"0.25\">¼×</option>\
         <option value=\"1\" selected>1× (real time)</option><option value=\"2\">2×</option>\
         <option value=\"5\">5×</option><option value=\"10\">10×</option></select></label> \
         <input class=\"qn-time\" type=\"range\" min=\"0\" max=\"{}\" step=\"{}\" value=\"0\" \
         aria-label=\"time (s)\"> <span class=\"qn-clock\">t = 0.00 s</span> \
         <button class=\"qn-home\" type=\"button\">reset view</button><br>",
        super::html::url_segment(&v.scene),
        esc(&v.scene),
        v.duration,
        v.dt
    );
    for f in &v.flights {
        let _ = write!(
            o,
            "<label class=\"qn-toggle\"><input class=\"qn-flight\" type=\"checkbox\" checked \
             data-flight=\"{n}\"><span class=\"swatch\" style=\"background:rgb({},{},{})\"></span>{n} \
             ({})</label> ",
            f.color[0],
            f.color[1],
            f.color[2],
            esc(&f.outcome),
            n = esc(&f.name)
        );
    }
    o.push_str(
        "</div>\n<table class=\"qn-table\"><thead><tr><th class=\"l\">at the cursor</th>\
         <th>η<sub>min</sub> (m)</th><th>h(z) (m²)</th><th>speed (m/s)</th><th>height (m)</th>\
         </tr></thead><tbody class=\"qn-values\"></tbody></table>\n<p class=\"qn-note\">Drag to \
         orbit, right-drag to pan, scroll to zoom. Obstacles to scale: known grey, unknown to \
         the planner magenta, moving ones outlined orange with their track; the planned path \
         black; each flight's path in its colour (bright up to the cursor), its body to scale, \
         its reference point (black dot) and red dots where contacts began.</p>\n\
         <script type=\"application/json\" class=\"qn-data\">",
    );
    o.push_str(&v.to_script_json());
    o.push_str("</script>\n</div>\n");
    o
}

/// The style of the viewer blocks.
pub(crate) const STYLE: &str = r#"
.qn-viewer { margin: 0.8em 0 1.2em 0; max-width: 1000px; }
.qn-canvas { width: 100%; aspect-ratio: 16 / 9; border: 1px solid #ccc; display: block; touch-action: none; }
.qn-controls { margin: 0.4em 0; font-size: 0.9em; line-height: 2em; }
.qn-time { width: 45%; vertical-align: middle; }
.qn-toggle { margin-right: 1em; }
.qn-table td.qn-bad { color: #b00000; font-weight: bold; }
.qn-note { font-size: 0.85em; color: #444; max-width: 1000px; }
"#;

/// The scripts every page with viewers ends with: three.js, then the viewer.
pub(crate) fn scripts() -> String {
    let mut s = String::with_capacity(THREE_JS.len() + VIEWER_JS.len() + 64);
    s.push_str("<script>");
    s.push_str(THREE_JS);
    s.push_str("</script>\n<script>");
    s.push_str(VIEWER_JS);
    s.push_str("</script>\n");
    s
}
