//! Scene views drawn to scale: the top view (x–y), the side view (a vertical section along the
//! planned path), the 3D view, and the plan view of `quadnav plan --plot`.

use super::contact_starts;
use super::render::{contact_element, goal_element, start_element};
use super::render::{
    ctrl_rgb, draw_legend, frame, stroke, DrawResult, Drawing, Glyph, OrMsg, FONT, GRID, KNOWN,
    LEGEND_W, MARGIN, PATH, TITLE_H, UNKNOWN, X_LABEL_H, Y_LABEL_W,
};
use crate::experiment::Prepared;
use crate::math::Vec3;
use crate::planning::{Plan, Reference};
use crate::scene::Scene;
use crate::sim::Flight;
use crate::world::{Motion, Obstacle, Primitive, World};
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// A 2D chart in metres on both axes.
pub(crate) type MapChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the start and goal markers at data coordinates `start` and `goal` (m).
pub(crate) fn draw_start_goal<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    start: (f64, f64),
    goal: (f64, f64),
) -> DrawResult {
    chart
        .draw_series(std::iter::once(start_element!(start)))
        .msg()?;
    chart
        .draw_series(std::iter::once(goal_element!(goal)))
        .msg()?;
    Ok(())
}

/// Appends the legend entries of the start, goal and (when there are any) contact markers.
fn push_marker_entries(entries: &mut Vec<(String, Glyph)>, contacts: bool) {
    entries.push(("start".into(), Glyph::Start));
    entries.push(("goal".into(), Glyph::Goal));
    if contacts {
        entries.push(("contact start".into(), Glyph::Contact));
    }
}

/// Canvas size and data ranges of a to-scale map: one metre is the same number of pixels on
/// both axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MapLayout {
    /// Horizontal data range (m).
    pub x: (f64, f64),
    /// Vertical data range (m).
    pub y: (f64, f64),
    /// Canvas width (px).
    pub w: u32,
    /// Canvas height (px).
    pub h: u32,
    /// Whether the canvas has a legend strip on the right.
    pub legend: bool,
    /// Height of the x label area (px).
    pub x_label_h: u32,
    /// Width of the y label area (px).
    pub y_label_w: u32,
}

impl MapLayout {
    /// The layout of a `width` px wide canvas showing at least `x` × `y` (m) to scale, with a
    /// legend strip and full axis labels; the plot is at most 1.2 times as tall as wide.
    pub(crate) fn new(x: (f64, f64), y: (f64, f64), width: u32, legend: bool) -> MapLayout {
        Self::with_labels(x, y, width, legend, X_LABEL_H, Y_LABEL_W)
    }

    /// As [`MapLayout::new`] with label areas of the given sizes (px).
    pub(crate) fn with_labels(
        x: (f64, f64),
        y: (f64, f64),
        width: u32,
        legend: bool,
        x_label_h: u32,
        y_label_w: u32,
    ) -> MapLayout {
        let extra_w = 2 * MARGIN + y_label_w + if legend { LEGEND_W } else { 0 };
        let extra_h = TITLE_H + 2 * MARGIN + x_label_h;
        let width = width.max(extra_w + 100);
        let plot_w = f64::from(width - extra_w);
        let dx = (x.1 - x.0).max(1e-3);
        let dy = (y.1 - y.0).max(1e-3);
        let max_h = plot_w * 1.2;
        let scale = (plot_w / dx).min(max_h / dy);
        let plot_h = (dy * scale).round().max(40.0);
        // Expand both ranges about their centres so the plot area is exactly to scale.
        let half_x = plot_w / scale / 2.0;
        let half_y = plot_h / scale / 2.0;
        let cx = (x.0 + x.1) / 2.0;
        let cy = (y.0 + y.1) / 2.0;
        MapLayout {
            x: (cx - half_x, cx + half_x),
            y: (cy - half_y, cy + half_y),
            w: width,
            h: extra_h + plot_h as u32,
            legend,
            x_label_h,
            y_label_w,
        }
    }

    /// Builds the chart on `area` (the canvas below the title, without the legend strip).
    pub(crate) fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> DrawResult<MapChart<'a, DB>> {
        ChartBuilder::on(area)
            .margin(MARGIN)
            .x_label_area_size(self.x_label_h)
            .y_label_area_size(self.y_label_w)
            .build_cartesian_2d(self.x.0..self.x.1, self.y.0..self.y.1)
            .msg()
    }
}

/// Draws the mesh of a map chart with axis names.
fn map_mesh<DB: DrawingBackend>(chart: &mut MapChart<'_, DB>, x: &str, y: &str) -> DrawResult {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let fx = |v: &f64| super::render::tick_label(xr.end - xr.start, *v);
    let fy = |v: &f64| super::render::tick_label(yr.end - yr.start, *v);
    chart
        .configure_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(x)
        .y_desc(y)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(WHITE)
        .bold_line_style(GRID)
        .draw()
        .msg()
}

/// Vertical extent (m) of a primitive.
fn height(p: &Primitive) -> f64 {
    match *p {
        Primitive::Cuboid { half, .. } => 2.0 * half.z,
        Primitive::Sphere { radius, .. } => 2.0 * radius,
        Primitive::Cylinder { half_height, .. } => 2.0 * half_height,
        Primitive::Mesh(ref m) => {
            let (lo, hi) = m.shape.aabb();
            hi.z - lo.z
        }
    }
}

fn circle(c: (f64, f64), r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

/// Footprint (x, y) of a primitive displaced by `d` (m): a yawed rectangle or a circle.
pub(crate) fn footprint(p: &Primitive, d: Vec3) -> Vec<(f64, f64)> {
    match *p {
        Primitive::Cuboid { center, half, yaw } => {
            let c = center + d;
            let (s, co) = yaw.sin_cos();
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|(a, b)| {
                    let (lx, ly) = (a * half.x, b * half.y);
                    (c.x + co * lx - s * ly, c.y + s * lx + co * ly)
                })
                .collect()
        }
        Primitive::Sphere { center, radius } => {
            circle((center.x + d.x, center.y + d.y), radius, 40)
        }
        Primitive::Cylinder { center, radius, .. } => {
            circle((center.x + d.x, center.y + d.y), radius, 40)
        }
        Primitive::Mesh(ref m) => mesh_hull(m, d),
    }
}

/// The convex hull (x, y) of a mesh's vertices displaced by `d` (m): its footprint's outline
/// (a mesh's own footprint may be concave; the views draw each mesh of a scene as its hull
/// when its triangles are not drawn one by one, [`mesh_footprints`]).
fn mesh_hull(m: &crate::world::Mesh, d: Vec3) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = m
        .shape
        .vertices()
        .iter()
        .map(|v| (v.x + d.x, v.y + d.y))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    // Andrew's monotone chain.
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The footprints (x, y) of a mesh's upward- or downward-facing triangles displaced by `d`
/// (m): together they cover its footprint exactly, concave or not.
pub(crate) fn mesh_footprints(m: &crate::world::Mesh, d: Vec3) -> Vec<Vec<(f64, f64)>> {
    m.shape
        .triangles()
        .filter(|t| (t[1] - t[0]).cross(t[2] - t[0]).z > 0.0)
        .map(|t| t.iter().map(|v| (v.x + d.x, v.y + d.y)).collect())
        .collect()
}

/// Draws a point sensor's map points (m, world) in x–y as dots of `colour` (half over white);
/// points closer than 2 cm in x–y to one already drawn are skipped.
pub(crate) fn draw_sensed_points<'p, DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    points: impl Iterator<Item = &'p Vec3>,
    colour: RGBColor,
) -> DrawResult {
    let mut seen = std::collections::BTreeSet::new();
    let dots: Vec<(f64, f64)> = points
        .filter(|p| seen.insert(((p.x / 0.02).floor() as i64, (p.y / 0.02).floor() as i64)))
        .map(|p| (p.x, p.y))
        .collect();
    let mix = |x: u8| ((f64::from(x) + 255.0) / 2.0).round() as u8;
    let dot = RGBColor(mix(colour.0), mix(colour.1), mix(colour.2));
    chart
        .draw_series(dots.into_iter().map(|c| Circle::new(c, 1, dot.filled())))
        .msg()?;
    Ok(())
}

/// Fills and outlines one obstacle's footprint at displacement `d`; parts are shaded by how tall
/// they are relative to `z_span` (m), so a lintel over a doorway is lighter than the wall.
pub(crate) fn draw_footprint<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    ob: &Obstacle,
    d: Vec3,
    z_span: f64,
    fade: f64,
) -> DrawResult {
    let colour = if ob.known { KNOWN } else { UNKNOWN };
    for part in ob.parts() {
        if let Primitive::Mesh(m) = part {
            // A mesh: its upward faces, which tile its footprint (concave ones too).
            let alpha = (0.12 + 0.6 * height(part) / z_span.max(1e-6)).clamp(0.12, 0.72) * fade;
            chart
                .draw_series(
                    mesh_footprints(m, d)
                        .into_iter()
                        .map(|tri| Polygon::new(tri, colour.mix(alpha).filled())),
                )
                .msg()?;
            continue;
        }
        let poly = footprint(part, d);
        let alpha = (0.12 + 0.6 * height(part) / z_span.max(1e-6)).clamp(0.12, 0.72) * fade;
        let mut outline = poly.clone();
        outline.push(poly[0]);
        chart
            .draw_series(std::iter::once(Polygon::new(
                poly,
                colour.mix(alpha).filled(),
            )))
            .msg()?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                stroke(colour, 1).color.mix(fade.min(1.0) * 0.9),
            )))
            .msg()?;
    }
    Ok(())
}

/// Times (s) at which a moving obstacle is drawn in a still view: every "nice" step over
/// `[0, t_end]`, skipping times at which it has not moved since the last one drawn.
pub(crate) fn snapshot_times(motion: &Motion, t_end: f64) -> Vec<f64> {
    let step = nice_step(t_end / 4.0);
    let mut out: Vec<f64> = Vec::new();
    let mut last: Option<Vec3> = None;
    let mut k = 0;
    loop {
        let t = k as f64 * step;
        if t > t_end + 1e-9 {
            break;
        }
        let d = motion.displacement(t);
        if last.is_none_or(|l| (l - d).length() > 1e-6) {
            out.push(t);
            last = Some(d);
        }
        k += 1;
    }
    out
}

fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = 10f64.powf(x.log10().floor());
    let m = x / e;
    let n = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    n * e
}

/// The track (x, y) of a moving obstacle's bounding centre over `[0, t_end]` (s).
fn track(ob: &Obstacle, t_end: f64) -> Vec<(f64, f64)> {
    let n = 200;
    (0..=n)
        .map(|k| {
            let c = ob.bound_center(t_end * k as f64 / n as f64);
            (c.x, c.y)
        })
        .collect()
}

/// Flight duration of a comparison (s): the longest log, at least the reference duration.
pub(crate) fn t_end(prepared: &Prepared, flights: &[Flight]) -> f64 {
    flights
        .iter()
        .filter_map(|f| f.log.last().map(|r| r.t))
        .fold(prepared.reference.duration(), f64::max)
}

/// The x–y range of a scene's bounds, widened to what the flights reached.
pub(crate) fn xy_range(scene: &Scene, flights: &[Flight]) -> ((f64, f64), (f64, f64)) {
    let b = &scene.bounds;
    let (mut x0, mut x1, mut y0, mut y1) = (b.min.x, b.max.x, b.min.y, b.max.y);
    for f in flights {
        for r in &f.log {
            if r.position.is_finite() {
                x0 = x0.min(r.position.x);
                x1 = x1.max(r.position.x);
                y0 = y0.min(r.position.y);
                y1 = y1.max(r.position.y);
            }
        }
    }
    let px = 0.02 * (x1 - x0);
    let py = 0.02 * (y1 - y0);
    ((x0 - px, x1 + px), (y0 - py, y1 + py))
}

// ---- top view ----------------------------------------------------------------------------------

/// The top view (x–y) of a comparison.
pub(crate) struct TopView<'a> {
    pub prepared: &'a Prepared,
    pub flights: &'a [Flight],
    pub layout: MapLayout,
}

impl Drawing for TopView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let p = self.prepared;
        let scene = &p.scene;
        let title = format!("{} — top view (x–y, to scale)", scene.name);
        let (body, legend) = frame(root, &title)?;
        let mut chart = self.layout.chart(&body)?;
        map_mesh(&mut chart, "x (m)", "y (m)")?;
        let z_span = scene.bounds.max.z - scene.bounds.min.z;
        let t_end = t_end(p, self.flights);
        let mut has_unknown = false;
        let mut has_moving = false;
        for ob in &scene.world.obstacles {
            has_unknown |= !ob.known;
            if ob.motion.is_moving() {
                has_moving = true;
                let times = snapshot_times(&ob.motion, t_end);
                for (i, &t) in times.iter().enumerate() {
                    let fade = 0.45 + 0.55 * (i + 1) as f64 / times.len() as f64;
                    draw_footprint(&mut chart, ob, ob.motion.displacement(t), z_span, fade)?;
                    let c = ob.bound_center(t);
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("{t:.0} s"),
                            (c.x + ob.bound_radius() * 0.8, c.y + ob.bound_radius() * 0.8),
                            (FONT, 12).into_font().color(&UNKNOWN),
                        )))
                        .msg()?;
                }
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        track(ob, t_end),
                        5,
                        4,
                        stroke(UNKNOWN, 2),
                    )))
                    .msg()?;
            } else {
                draw_footprint(&mut chart, ob, Vec3::ZERO, z_span, 1.0)?;
            }
        }
        let path: Vec<(f64, f64)> = p.plan.path.iter().map(|v| (v.x, v.y)).collect();
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                path,
                8,
                5,
                stroke(PATH, 2),
            )))
            .msg()?;
        let mut has_sensed = false;
        for f in self.flights {
            // Every point the flight's depth camera or LiDAR put into its map.
            has_sensed |= !f.sensed.is_empty();
            draw_sensed_points(
                &mut chart,
                f.sensed.iter().flat_map(|fr| fr.points.iter()),
                ctrl_rgb(&f.summary.controller),
            )?;
        }
        let buckets = 4 * self.layout.w as usize;
        for f in self.flights {
            let pts: Vec<(f64, f64)> = f.log.iter().map(|r| (r.position.x, r.position.y)).collect();
            chart
                .draw_series(LineSeries::new(
                    thin(&pts, buckets),
                    stroke(ctrl_rgb(&f.summary.controller), 2),
                ))
                .msg()?;
        }
        let s = p.reference.start();
        let g = p.reference.goal();
        draw_start_goal(&mut chart, (s.x, s.y), (g.x, g.y))?;
        let mut n_contacts = 0;
        for f in self.flights {
            let marks = contact_starts(&f.log);
            n_contacts += marks.len();
            chart
                .draw_series(marks.iter().map(|&i| {
                    let r = f.log[i].position;
                    contact_element!((r.x, r.y))
                }))
                .msg()?;
        }
        let mut entries = controller_entries(self.flights);
        entries.push(("planned path".into(), Glyph::Dashed(PATH)));
        entries.push(("known obstacle".into(), Glyph::Fill(KNOWN, 0.5)));
        if has_unknown {
            entries.push(("unknown obstacle".into(), Glyph::Fill(UNKNOWN, 0.5)));
        }
        if has_moving {
            entries.push(("moving obstacle track".into(), Glyph::Dashed(UNKNOWN)));
        }
        if has_sensed {
            entries.push(("points sensed (map)".into(), Glyph::Fill(BLACK, 0.35)));
        }
        push_marker_entries(&mut entries, n_contacts > 0);
        draw_legend(&legend, &entries)
    }
}

/// Legend entries of the flown controllers.
pub(crate) fn controller_entries(flights: &[Flight]) -> Vec<(String, Glyph)> {
    flights
        .iter()
        .map(|f| {
            let n = &f.summary.controller;
            (format!("{n} flown"), Glyph::Line(ctrl_rgb(n), 3))
        })
        .collect()
}

/// Keeps every k-th point of a path (and the last) so at most about `max` remain.
fn thin(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let k = pts.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<(f64, f64)> = pts.iter().step_by(k).copied().collect();
    if let Some(&last) = pts.last() {
        if out.last() != Some(&last) {
            out.push(last);
        }
    }
    out
}

// ---- side view ---------------------------------------------------------------------------------

/// Colour of known obstacles in the section.
const KNOWN_SECTION: RGBColor = RGBColor(170, 170, 170);
/// Colour of unknown obstacles in the section.
const UNKNOWN_SECTION: RGBColor = RGBColor(228, 170, 220);

/// Arc length (m) and horizontal unit tangent of the reference at time `t` (s).
fn along(reference: &Reference, t: f64) -> (f64, Vec3) {
    let l = reference.length();
    let s = (reference.speed() * t).clamp(0.0, l);
    let wps = reference.waypoints();
    let cum = reference.cumulative_lengths();
    let i = cum
        .partition_point(|&c| c <= s)
        .saturating_sub(1)
        .min(wps.len() - 2);
    let d = wps[i + 1] - wps[i];
    let h = Vec3::new(d.x, d.y, 0.0);
    let tangent = if h.length() > 1e-9 {
        h / h.length()
    } else {
        Vec3::ZERO
    };
    (s, tangent)
}

/// The side view: a vertical section of the world along the planned path (horizontal axis: arc
/// length along the path; obstacles are cut where the reference passes, moving ones at the time
/// the reference point is there).
pub(crate) struct SideView<'a> {
    pub prepared: &'a Prepared,
    pub flights: &'a [Flight],
    pub layout: MapLayout,
}

impl SideView<'_> {
    /// The layout for a `width` px figure.
    pub(crate) fn layout(prepared: &Prepared, flights: &[Flight], width: u32) -> MapLayout {
        let b = &prepared.scene.bounds;
        let l = prepared.reference.length();
        let (mut z0, mut z1) = (b.min.z, b.max.z);
        for f in flights {
            for r in &f.log {
                if r.position.z.is_finite() {
                    z0 = z0.min(r.position.z);
                    z1 = z1.max(r.position.z);
                }
            }
        }
        MapLayout::new(
            (-0.02 * l, 1.02 * l),
            (z0, z1 + 0.05 * (z1 - z0)),
            width,
            true,
        )
    }

    /// Run-length cells `(s0, s1, z0, z1, known)` of the section through the obstacles.
    fn section(&self, cols: usize, rows: usize) -> Vec<(f64, f64, f64, f64, bool)> {
        let p = self.prepared;
        let world: &World = &p.scene.world;
        let r = &p.reference;
        let (sx0, sx1) = (0.0, r.length());
        let (z0, z1) = self.layout.y;
        let ds = (sx1 - sx0) / cols as f64;
        let dz = (z1 - z0) / rows as f64;
        let speed = r.speed().max(1e-9);
        // Column points and times.
        let cols_xy: Vec<(Vec3, f64)> = (0..cols)
            .map(|i| {
                let s = sx0 + (i as f64 + 0.5) * ds;
                let t = s / speed;
                (r.sample(t).position, t)
            })
            .collect();
        let mut out = Vec::new();
        for j in 0..rows {
            let z = z0 + (j as f64 + 0.5) * dz;
            let mut run: Option<(usize, bool)> = None;
            // One extra, empty cell closes the last run.
            for (i, col) in cols_xy
                .iter()
                .map(Some)
                .chain(std::iter::once(None))
                .enumerate()
            {
                let cell = if let Some(&(c, t)) = col {
                    let q = Vec3::new(c.x, c.y, z);
                    let mut hit: Option<bool> = None;
                    for ob in &world.obstacles {
                        if (q - ob.bound_center(t)).length() > ob.bound_radius() {
                            continue;
                        }
                        if ob.signed_distance(q, t).distance <= 0.0 {
                            hit = Some(hit.unwrap_or(false) || ob.known);
                            if ob.known {
                                break;
                            }
                        }
                    }
                    hit
                } else {
                    None
                };
                let same = matches!((run, cell), (Some((_, k)), Some(c)) if k == c);
                if !same {
                    if let Some((start, k)) = run {
                        out.push((
                            sx0 + start as f64 * ds,
                            sx0 + i as f64 * ds,
                            z - dz / 2.0,
                            z + dz / 2.0,
                            k,
                        ));
                    }
                    run = cell.map(|c| (i, c));
                }
            }
        }
        out
    }
}

impl Drawing for SideView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let p = self.prepared;
        let title = format!(
            "{} — side view: section along the planned path (to scale)",
            p.scene.name
        );
        let (body, legend) = frame(root, &title)?;
        let mut chart = self.layout.chart(&body)?;
        map_mesh(&mut chart, "distance along the planned path s (m)", "z (m)")?;
        // About one cell per 2 px.
        let (px, py) = chart.plotting_area().dim_in_pixel();
        let cols = (px / 2).max(10) as usize;
        let rows = (py / 2).max(5) as usize;
        let cells = self.section(cols, rows);
        let has_unknown = cells.iter().any(|c| !c.4);
        chart
            .draw_series(cells.iter().map(|&(s0, s1, z0, z1, known)| {
                Rectangle::new(
                    [(s0, z0), (s1, z1)],
                    if known {
                        KNOWN_SECTION
                    } else {
                        UNKNOWN_SECTION
                    }
                    .filled(),
                )
            }))
            .msg()?;
        // Ground.
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(self.layout.x.0, 0.0), (self.layout.x.1, 0.0)],
                stroke(RGBColor(120, 90, 40), 2),
            )))
            .msg()?;
        let r = &p.reference;
        let planned: Vec<(f64, f64)> = r
            .waypoints()
            .iter()
            .zip(r.cumulative_lengths())
            .map(|(w, s)| (*s, w.z))
            .collect();
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                planned,
                8,
                5,
                stroke(PATH, 2),
            )))
            .msg()?;
        let project = |row: &crate::sim::LogRow| {
            let (s, tangent) = along(r, row.t);
            let off = (row.position - row.reference).dot(tangent);
            (s + off, row.position.z)
        };
        let mut n_contacts = 0;
        for f in self.flights {
            let pts: Vec<(f64, f64)> = f.log.iter().map(project).collect();
            chart
                .draw_series(LineSeries::new(
                    decimate_path(&pts, 4 * self.layout.w as usize),
                    stroke(ctrl_rgb(&f.summary.controller), 2),
                ))
                .msg()?;
        }
        draw_start_goal(&mut chart, (0.0, r.start().z), (r.length(), r.goal().z))?;
        for f in self.flights {
            let marks = contact_starts(&f.log);
            n_contacts += marks.len();
            chart
                .draw_series(marks.iter().map(|&i| contact_element!(project(&f.log[i]))))
                .msg()?;
        }
        let mut entries = controller_entries(self.flights);
        entries.push(("planned path".into(), Glyph::Dashed(PATH)));
        entries.push(("obstacle section".into(), Glyph::Fill(KNOWN_SECTION, 1.0)));
        if has_unknown {
            entries.push(("unknown, section".into(), Glyph::Fill(UNKNOWN_SECTION, 1.0)));
        }
        push_marker_entries(&mut entries, n_contacts > 0);
        draw_legend(&legend, &entries)
    }
}

fn decimate_path(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    thin(pts, max)
}

// ---- 3D view -------------------------------------------------------------------------------------

/// The 3D view of a comparison: obstacles as translucent solids (static ones at rest, a
/// crossing obstacle where it crosses the reference, other moving ones at t = 0, with their
/// tracks), the planned path and the flown paths.
pub(crate) struct View3d<'a> {
    pub prepared: &'a Prepared,
    pub flights: &'a [Flight],
}

/// Faces (as 3D polygons, world x, y, z) of a primitive displaced by `d`.
fn faces(p: &Primitive, d: Vec3) -> Vec<Vec<Vec3>> {
    match *p {
        Primitive::Cuboid { center, half, yaw } => {
            let c = center + d;
            let (s, co) = yaw.sin_cos();
            let corner = |a: f64, b: f64, z: f64| {
                let (lx, ly) = (a * half.x, b * half.y);
                Vec3::new(
                    c.x + co * lx - s * ly,
                    c.y + s * lx + co * ly,
                    c.z + z * half.z,
                )
            };
            let ring = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
            let bottom: Vec<Vec3> = ring.iter().map(|(a, b)| corner(*a, *b, -1.0)).collect();
            let top: Vec<Vec3> = ring.iter().map(|(a, b)| corner(*a, *b, 1.0)).collect();
            let mut out = vec![bottom.clone(), top.clone()];
            for k in 0..4 {
                let n = (k + 1) % 4;
                out.push(vec![bottom[k], bottom[n], top[n], top[k]]);
            }
            out
        }
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => {
            let c = center + d;
            let n = 16;
            let ring: Vec<(f64, f64)> = circle((c.x, c.y), radius, n);
            let bottom: Vec<Vec3> = ring
                .iter()
                .map(|&(x, y)| Vec3::new(x, y, c.z - half_height))
                .collect();
            let top: Vec<Vec3> = ring
                .iter()
                .map(|&(x, y)| Vec3::new(x, y, c.z + half_height))
                .collect();
            let mut out = vec![top.clone()];
            for k in 0..n {
                let m = (k + 1) % n;
                out.push(vec![bottom[k], bottom[m], top[m], top[k]]);
            }
            out
        }
        Primitive::Mesh(ref m) => m
            .shape
            .triangles()
            .map(|t| t.iter().map(|v| *v + d).collect())
            .collect(),
        Primitive::Sphere { center, radius } => {
            let c = center + d;
            let (nl, nm) = (6, 12);
            let pt = |i: usize, j: usize| {
                let th = std::f64::consts::PI * i as f64 / nl as f64;
                let ph = std::f64::consts::TAU * j as f64 / nm as f64;
                c + Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * radius
            };
            let mut out = Vec::new();
            for i in 0..nl {
                for j in 0..nm {
                    out.push(vec![pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1)]);
                }
            }
            out
        }
    }
}

impl Drawing for View3d<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let p = self.prepared;
        let scene = &p.scene;
        let b = &scene.bounds;
        let title = format!("{} — 3D view (m, to scale)", scene.name);
        let (body, legend) = frame(root, &title)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .build_cartesian_3d(b.min.x..b.max.x, b.min.z..b.max.z, -b.max.y..-b.min.y)
            .msg()?;
        // Pixel sizes proportional to the metres on each axis: to scale.
        let (pw, ph) = body.dim_in_pixel();
        let (dx, dy, dz) = (b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z);
        let unit = f64::from(pw.min(ph)) * 0.9 / dx.max(dy).max(dz);
        chart.set_3d_pixel_range(((dx * unit) as i32, (dz * unit) as i32, (dy * unit) as i32));
        chart.with_projection(|mut pb| {
            pb.yaw = 0.75;
            pb.pitch = 0.45;
            pb.scale = 0.95;
            pb.into_matrix()
        });
        let metres = |v: &f64| format!("{v:.0}");
        let flipped = |v: &f64| format!("{:.0}", -v);
        chart
            .configure_axes()
            .x_formatter(&metres)
            .y_formatter(&metres)
            .z_formatter(&flipped)
            .x_labels(6)
            .y_labels(3)
            .z_labels(5)
            .label_style((FONT, 12))
            .light_grid_style(RGBColor(240, 240, 240))
            .bold_grid_style(GRID)
            .max_light_lines(2)
            .draw()
            .msg()?;
        // Chart axes: x, then z up, then −y in depth (keeps the world right-handed on screen).
        let to3 = |v: Vec3| (v.x, v.z, -v.y);
        let t_end = t_end(p, self.flights);
        for ob in &scene.world.obstacles {
            let colour = if ob.known { KNOWN } else { UNKNOWN };
            let d = if ob.motion.is_moving() {
                match ob.motion {
                    Motion::Crossing { at_time, .. } => ob.motion.displacement(at_time),
                    _ => ob.motion.displacement(0.0),
                }
            } else {
                Vec3::ZERO
            };
            for part in ob.parts() {
                let alpha = if matches!(part, Primitive::Sphere { .. }) {
                    0.08
                } else {
                    0.12
                };
                chart
                    .draw_series(faces(part, d).into_iter().map(|f| {
                        Polygon::new(
                            f.into_iter().map(to3).collect::<Vec<_>>(),
                            colour.mix(alpha).filled(),
                        )
                    }))
                    .msg()?;
            }
            if ob.motion.is_moving() {
                let n = 100;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        (0..=n)
                            .map(|k| to3(ob.bound_center(t_end * k as f64 / n as f64)))
                            .collect::<Vec<_>>(),
                        stroke(UNKNOWN, 2),
                    )))
                    .msg()?;
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                p.plan.path.iter().map(|v| to3(*v)).collect::<Vec<_>>(),
                stroke(PATH, 2),
            )))
            .msg()?;
        for f in self.flights {
            let pts: Vec<(f64, f64, f64)> =
                f.log.iter().step_by(4).map(|r| to3(r.position)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    stroke(ctrl_rgb(&f.summary.controller), 2),
                )))
                .msg()?;
        }
        chart
            .draw_series(std::iter::once(start_element!(to3(p.reference.start()))))
            .msg()?;
        chart
            .draw_series(std::iter::once(goal_element!(to3(p.reference.goal()))))
            .msg()?;
        let mut n_contacts = 0;
        for f in self.flights {
            let marks = contact_starts(&f.log);
            n_contacts += marks.len();
            chart
                .draw_series(
                    marks
                        .iter()
                        .map(|&i| contact_element!(to3(f.log[i].position))),
                )
                .msg()?;
        }
        let mut entries = controller_entries(self.flights);
        entries.push(("planned path".into(), Glyph::Line(PATH, 2)));
        entries.push(("known obstacle".into(), Glyph::Fill(KNOWN, 0.3)));
        if scene.world.obstacles.iter().any(|o| !o.known) {
            entries.push(("unknown obstacle".into(), Glyph::Fill(UNKNOWN, 0.3)));
        }
        if scene.world.obstacles.iter().any(|o| o.motion.is_moving()) {
            entries.push(("moving obstacle track".into(), Glyph::Line(UNKNOWN, 2)));
        }
        push_marker_entries(&mut entries, n_contacts > 0);
        draw_legend(&legend, &entries)
    }
}

// ---- plan view -----------------------------------------------------------------------------------

/// Start tree edges.
const TREE_START: RGBColor = RGBColor(90, 150, 225);
/// Goal tree edges.
const TREE_GOAL: RGBColor = RGBColor(240, 150, 70);
/// Raw RRT path.
const RAW_PATH: RGBColor = RGBColor(150, 30, 30);

/// The plan view of `quadnav plan --plot`: both RRT-Connect trees, the raw and the final path.
pub(crate) struct PlanView<'a> {
    pub scene: &'a Scene,
    pub plan: &'a Plan,
    pub layout: MapLayout,
}

/// Splits the tree edges into (start tree, goal tree).
///
impl PlanView<'_> {
    /// The layout of a `width` px plan view of `scene`.
    pub(crate) fn layout(scene: &Scene, width: u32) -> MapLayout {
        let ((x0, x1), (y0, y1)) = xy_range(scene, &[]);
        MapLayout::new((x0, x1), (y0, y1), width, true)
    }
}

impl Drawing for PlanView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (scene, plan) = (self.scene, self.plan);
        let title = format!(
            "{} — RRT-Connect plan, seed {}: {} vertices, {} iterations, path {:.2} m",
            scene.name, plan.seed, plan.vertices, plan.iterations, plan.length_m
        );
        let (body, legend) = frame(root, &title)?;
        let mut chart = self.layout.chart(&body)?;
        map_mesh(&mut chart, "x (m)", "y (m)")?;
        let z_span = scene.bounds.max.z - scene.bounds.min.z;
        let mut has_unknown = false;
        for ob in &scene.world.obstacles {
            // A crossing motion is placed relative to the reference, which `plan` does not
            // build: such obstacles have no meaningful position here.
            if matches!(ob.motion, Motion::Crossing { .. }) {
                continue;
            }
            has_unknown |= !ob.known;
            draw_footprint(&mut chart, ob, ob.motion.displacement(0.0), z_span, 1.0)?;
        }
        let start = plan.path.first().copied().unwrap_or(scene.start);
        let goal = plan.path.last().copied().unwrap_or(scene.goal);
        let (ta, tb) = plan.tree_edges.split_at(plan.start_tree_edges);
        for (edges, colour) in [(ta, TREE_START), (tb, TREE_GOAL)] {
            chart
                .draw_series(edges.iter().map(|(a, b)| {
                    PathElement::new(vec![(a.x, a.y), (b.x, b.y)], stroke(colour, 1))
                }))
                .msg()?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                plan.raw_path.iter().map(|v| (v.x, v.y)).collect::<Vec<_>>(),
                stroke(RAW_PATH, 2),
            )))
            .msg()?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                plan.path.iter().map(|v| (v.x, v.y)).collect::<Vec<_>>(),
                stroke(PATH, 3),
            )))
            .msg()?;
        chart
            .draw_series(
                plan.path
                    .iter()
                    .map(|v| Circle::new((v.x, v.y), 3, PATH.filled())),
            )
            .msg()?;
        draw_start_goal(&mut chart, (start.x, start.y), (goal.x, goal.y))?;
        let mut entries = vec![
            (
                format!("start tree ({})", ta.len()),
                Glyph::Line(TREE_START, 2),
            ),
            (
                format!("goal tree ({})", tb.len()),
                Glyph::Line(TREE_GOAL, 2),
            ),
            ("raw path".to_string(), Glyph::Line(RAW_PATH, 2)),
            ("final path".to_string(), Glyph::Line(PATH, 3)),
            ("known obstacle".to_string(), Glyph::Fill(KNOWN, 0.5)),
        ];
        if has_unknown {
            entries.push(("unknown obstacle".into(), Glyph::Fill(UNKNOWN, 0.5)));
        }
        entries.push(("start".into(), Glyph::Start));
        entries.push(("goal".into(), Glyph::Goal));
        draw_legend(&legend, &entries)
    }
}
