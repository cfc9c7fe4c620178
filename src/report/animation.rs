//! The flight animation: an animated GIF of the top view with every controller of a comparison
//! in one frame — the flown trails, the vehicles (to scale), the reference point and the moving
//! obstacles over time.
//!
//! Frames are drawn with plotters into an RGB buffer, mapped onto one fixed 256-colour palette
//! and only the rectangle that changed since the previous frame is stored, so a 25 s flight at
//! 10 fps and 480 px is a few hundred kilobytes.

use super::render::{
    ctrl_rgb, ensure_font, stroke, tick_label, DrawResult, OrMsg, CONTACT, DISTURBANCE, FONT, GRID,
    KNOWN, MARK, PATH, TITLE_H, UNKNOWN,
};
use super::views::{draw_footprint, t_end, xy_range, MapChart, MapLayout};
use super::{ReportError, ReportOptions};
use crate::experiment::Prepared;
use crate::sim::{Flight, LogRow};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::path::Path;

/// What [`write_animation`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AnimationInfo {
    /// Number of frames.
    pub frames: usize,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
}

/// Width (px) of the time label cleared and redrawn on every frame.
const TIME_W: i32 = 104;

/// Row of `log` at time `t` (s): the last row at or before `t`.
fn row_at(log: &[LogRow], t: f64) -> Option<&LogRow> {
    let i = log.partition_point(|r| r.t <= t + 1e-9);
    log.get(i.saturating_sub(1))
}

/// Black header text at `x` (px), centred vertically in the title band.
fn header_text(text: String, x: i32) -> Text<'static, (i32, i32), String> {
    Text::new(
        text,
        (x, (TITLE_H / 2) as i32),
        TextStyle::from((FONT, 14).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center)),
    )
}

/// Draws the static part of every frame: obstacles that do not move, the planned path, start,
/// goal and the header with the controller names in their colours.
fn draw_background<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    prepared: &Prepared,
    flights: &[Flight],
    layout: &MapLayout,
) -> DrawResult {
    root.fill(&WHITE).msg()?;
    let (head, body) = root.split_vertically(TITLE_H);
    let mut x = TIME_W + 6;
    let name = prepared.scene.name.clone();
    let step = (name.chars().count() as i32 * 8 + 14).max(40);
    head.draw(&header_text(name, x)).msg()?;
    x += step;
    for f in flights {
        let n = f.summary.controller.clone();
        head.draw(&Rectangle::new(
            [
                (x, TITLE_H as i32 / 2 - 5),
                (x + 10, TITLE_H as i32 / 2 + 5),
            ],
            ctrl_rgb(&n).filled(),
        ))
        .msg()?;
        let w = n.chars().count() as i32 * 9 + 22;
        head.draw(&header_text(n, x + 14)).msg()?;
        x += w;
    }
    let mut chart = layout.chart(&body)?;
    let fx = |v: &f64| tick_label(layout.x.1 - layout.x.0, *v);
    let fy = |v: &f64| tick_label(layout.y.1 - layout.y.0, *v);
    chart
        .configure_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 11))
        .light_line_style(WHITE)
        .bold_line_style(GRID)
        .draw()
        .msg()?;
    // The static obstacles are drawn once, into the background; the moving ones per frame.
    draw_obstacles(&mut chart, prepared, false, 0.0)?;
    chart
        .draw_series(std::iter::once(DashedPathElement::new(
            prepared
                .plan
                .path
                .iter()
                .map(|v| (v.x, v.y))
                .collect::<Vec<_>>(),
            8,
            5,
            stroke(PATH, 1),
        )))
        .msg()?;
    let s = prepared.reference.start();
    let g = prepared.reference.goal();
    super::views::draw_start_goal(&mut chart, (s.x, s.y), (g.x, g.y))?;
    Ok(())
}

/// Builds the chart of a frame (same layout as the background, no mesh drawn).
fn frame_chart<'a, DB: DrawingBackend>(
    body: &'a DrawingArea<DB, Shift>,
    layout: &MapLayout,
) -> DrawResult<MapChart<'a, DB>> {
    layout.chart(body)
}

/// Adds the trail segments flown in `(t0, t1]` (s) to the persistent background.
fn draw_trails<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &MapLayout,
    flights: &[Flight],
    t0: f64,
    t1: f64,
) -> DrawResult {
    let (_, body) = root.split_vertically(TITLE_H);
    let mut chart = frame_chart(&body, layout)?;
    for f in flights {
        let a = f
            .log
            .partition_point(|r| r.t <= t0 + 1e-9)
            .saturating_sub(1);
        let b = f.log.partition_point(|r| r.t <= t1 + 1e-9);
        if b <= a + 1 {
            continue;
        }
        chart
            .draw_series(LineSeries::new(
                f.log[a..b].iter().map(|r| (r.position.x, r.position.y)),
                stroke(ctrl_rgb(&f.summary.controller), 2),
            ))
            .msg()?;
    }
    Ok(())
}

/// Draws the moving parts of the frame at time `t` (s).
fn draw_dynamic<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &MapLayout,
    prepared: &Prepared,
    flights: &[Flight],
    t: f64,
) -> DrawResult {
    let (head, body) = root.split_vertically(TITLE_H);
    let gust = prepared.scene.disturbances.iter().any(|d| d.active(t));
    head.draw(&Rectangle::new(
        [(0, 0), (TIME_W, TITLE_H as i32)],
        if gust {
            DISTURBANCE.mix(0.5).filled()
        } else {
            WHITE.filled()
        },
    ))
    .msg()?;
    head.draw(&Text::new(
        format!("t = {t:.1} s"),
        (8, (TITLE_H / 2) as i32),
        TextStyle::from((FONT, 14).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center)),
    ))
    .msg()?;
    let mut chart = frame_chart(&body, layout)?;
    let scene = &prepared.scene;
    draw_obstacles(&mut chart, prepared, true, t)?;
    // Vehicle radius to scale: half the body diagonal in x–y.
    let half = scene.vehicle.body_half();
    let r_m = (half.x * half.x + half.y * half.y).sqrt();
    let px_per_m = f64::from(chart.plotting_area().dim_in_pixel().0) / (layout.x.1 - layout.x.0);
    let r_px = ((r_m * px_per_m).round() as i32).max(3);
    let rp = prepared.reference.sample(t).position;
    chart
        .draw_series(std::iter::once(
            EmptyElement::at((rp.x, rp.y))
                + Circle::new((0, 0), 4, stroke(PATH, 2))
                + PathElement::new(vec![(-7, 0), (7, 0)], stroke(PATH, 1))
                + PathElement::new(vec![(0, -7), (0, 7)], stroke(PATH, 1)),
        ))
        .msg()?;
    for f in flights {
        // What the flight's depth camera or LiDAR has in its map now.
        if let Some(frame) = crate::perception::frames::frame_at(&f.sensed, t) {
            super::views::draw_sensed_points(
                &mut chart,
                frame.points.iter(),
                ctrl_rgb(&f.summary.controller),
            )?;
        }
    }
    for f in flights {
        let Some(row) = row_at(&f.log, t) else {
            continue;
        };
        let p = row.position;
        let c = ctrl_rgb(&f.summary.controller);
        let contact = row.eta_min <= 0.0;
        let el = EmptyElement::at((p.x, p.y))
            + Circle::new((0, 0), r_px + 1, BLACK.filled())
            + Circle::new((0, 0), r_px, c.filled());
        chart.draw_series(std::iter::once(el)).msg()?;
        if contact {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (p.x, p.y),
                    r_px + 4,
                    stroke(CONTACT, 3),
                )))
                .msg()?;
        }
    }
    Ok(())
}

/// The fixed palette: exact drawing colours first, then a 6×6×6 colour cube. RGB triplets.
fn palette() -> Vec<[u8; 3]> {
    let mut p: Vec<[u8; 3]> = vec![[255, 255, 255], [0, 0, 0]];
    for k in 1..16u8 {
        p.push([k * 16, k * 16, k * 16]);
    }
    let over_white = |c: RGBColor, a: f64| {
        let m = |x: u8| (f64::from(x) * a + 255.0 * (1.0 - a)).round() as u8;
        [m(c.0), m(c.1), m(c.2)]
    };
    for n in [
        "pd", "se3", "imp", "srf", "vrf", "pd+cbf", "se3+cbf", "imp+cbf", "srf+cbf", "vrf+cbf",
    ] {
        let c = ctrl_rgb(n);
        p.push([c.0, c.1, c.2]);
        p.push(over_white(c, 0.5));
    }
    for c in [CONTACT, UNKNOWN, MARK, GRID, KNOWN] {
        p.push([c.0, c.1, c.2]);
    }
    for a in [0.2, 0.35, 0.5, 0.7] {
        p.push(over_white(UNKNOWN, a));
    }
    p.push(over_white(DISTURBANCE, 0.5));
    // Known obstacles are filled at opacities between 0.12 and 0.72 by their height.
    for a in [0.15, 0.3, 0.45, 0.6] {
        p.push(over_white(KNOWN, a));
    }
    let levels = [0u8, 51, 102, 153, 204, 255];
    'cube: for r in levels {
        for g in levels {
            for b in levels {
                if p.len() >= 256 {
                    break 'cube;
                }
                p.push([r, g, b]);
            }
        }
    }
    p.truncate(256);
    p
}

/// Maps RGB colours to the nearest palette index, remembering every colour seen.
struct Quantizer {
    palette: Vec<[u8; 3]>,
    cache: HashMap<u32, u8>,
}

impl Quantizer {
    fn new() -> Self {
        Quantizer {
            palette: palette(),
            cache: HashMap::with_capacity(4096),
        }
    }

    fn index(&mut self, r: u8, g: u8, b: u8) -> u8 {
        let key = (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b);
        if let Some(&i) = self.cache.get(&key) {
            return i;
        }
        let mut best = (u32::MAX, 0u8);
        for (i, c) in self.palette.iter().enumerate() {
            let d = |a: u8, b: u8| {
                let x = i32::from(a) - i32::from(b);
                (x * x) as u32
            };
            // Weighted towards green, to which the eye is most sensitive.
            let e = 2 * d(r, c[0]) + 4 * d(g, c[1]) + 3 * d(b, c[2]);
            if e < best.0 {
                best = (e, i as u8);
            }
        }
        self.cache.insert(key, best.1);
        best.1
    }
}

/// Bounding box `(x0, y0, x1, y1)` (exclusive ends) of the pixels that differ between two RGB
/// buffers of width `w`; `None` when they are equal.
fn changed_rect(a: &[u8], b: &[u8], w: usize, h: usize) -> Option<(usize, usize, usize, usize)> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..h {
        let ra = &a[y * w * 3..(y + 1) * w * 3];
        let rb = &b[y * w * 3..(y + 1) * w * 3];
        if ra == rb {
            continue;
        }
        let first = (0..w).find(|&x| ra[x * 3..x * 3 + 3] != rb[x * 3..x * 3 + 3]);
        let last = (0..w)
            .rev()
            .find(|&x| ra[x * 3..x * 3 + 3] != rb[x * 3..x * 3 + 3]);
        if let (Some(f), Some(l)) = (first, last) {
            x0 = x0.min(f);
            x1 = x1.max(l + 1);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
    }
    (x0 != usize::MAX).then_some((x0, y0, x1, y1))
}

/// Frame times (s): `k / fps` for every k with `k / fps <= t_end`.
pub(crate) fn frame_times(t_end: f64, fps: u32) -> Vec<f64> {
    let n = (t_end * f64::from(fps) + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| k as f64 / f64::from(fps)).collect()
}

/// Writes the animation of a comparison to `path` (atomically).
pub(crate) fn write_animation(
    path: &Path,
    prepared: &Prepared,
    flights: &[Flight],
    opts: &ReportOptions,
) -> Result<AnimationInfo, ReportError> {
    ensure_font()?;
    let draw_err = |message: String| ReportError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let enc_err = |e: gif::EncodingError| ReportError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let (xr, yr) = xy_range(&prepared.scene, flights);
    let layout = MapLayout::with_labels(xr, yr, opts.gif_width, false, 22, 34);
    let (w, h) = (layout.w, layout.h);
    let (wu, hu) = (w as usize, h as usize);
    let (w16, h16) = match (u16::try_from(w), u16::try_from(h)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return Err(draw_err(format!("{w} × {h} px is too large for a GIF"))),
    };
    let mut base = vec![255u8; wu * hu * 3];
    {
        let root = BitMapBackend::with_buffer(&mut base, (w, h)).into_drawing_area();
        draw_background(&root, prepared, flights, &layout).map_err(draw_err)?;
        root.present().msg().map_err(draw_err)?;
    }
    let mut q = Quantizer::new();
    let flat: Vec<u8> = q.palette.iter().flatten().copied().collect();
    let mut out = Vec::new();
    let times = frame_times(t_end(prepared, flights), opts.gif_fps);
    {
        let mut enc = gif::Encoder::new(&mut out, w16, h16, &flat).map_err(enc_err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(enc_err)?;
        let mut prev: Option<Vec<u8>> = None;
        let mut frame = vec![0u8; base.len()];
        let fps = f64::from(opts.gif_fps);
        let mut t_prev = 0.0;
        for (k, &t) in times.iter().enumerate() {
            if k > 0 {
                let root = BitMapBackend::with_buffer(&mut base, (w, h)).into_drawing_area();
                draw_trails(&root, &layout, flights, t_prev, t).map_err(draw_err)?;
                root.present().msg().map_err(draw_err)?;
            }
            t_prev = t;
            frame.copy_from_slice(&base);
            {
                let root = BitMapBackend::with_buffer(&mut frame, (w, h)).into_drawing_area();
                draw_dynamic(&root, &layout, prepared, flights, t).map_err(draw_err)?;
                root.present().msg().map_err(draw_err)?;
            }
            let rect = match &prev {
                None => Some((0, 0, wu, hu)),
                Some(p) => changed_rect(p, &frame, wu, hu),
            };
            let (x0, y0, x1, y1) = rect.unwrap_or((0, 0, 1, 1));
            let mut idx = Vec::with_capacity((x1 - x0) * (y1 - y0));
            for y in y0..y1 {
                for x in x0..x1 {
                    let o = (y * wu + x) * 3;
                    idx.push(q.index(frame[o], frame[o + 1], frame[o + 2]));
                }
            }
            // Delays in centiseconds, rounded so that they add up to the real time.
            let cs = |k: usize| (k as f64 * 100.0 / fps).round() as i64;
            let delay = u16::try_from(cs(k + 1) - cs(k)).unwrap_or(u16::MAX);
            let f = gif::Frame {
                delay,
                dispose: gif::DisposalMethod::Keep,
                left: x0 as u16,
                top: y0 as u16,
                width: (x1 - x0) as u16,
                height: (y1 - y0) as u16,
                buffer: std::borrow::Cow::Owned(idx),
                ..gif::Frame::default()
            };
            enc.write_frame(&f).map_err(enc_err)?;
            match &mut prev {
                Some(p) => p.copy_from_slice(&frame),
                None => prev = Some(frame.clone()),
            }
        }
        enc.into_inner().map_err(enc_err)?;
    }
    super::render::quadnav_write(path, &out)?;
    Ok(AnimationInfo {
        frames: times.len(),
        width: w,
        height: h,
    })
}

/// Footprints of the static (`moving` false) or the moving obstacles at time `t` (s).
fn draw_obstacles<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    prepared: &Prepared,
    moving: bool,
    t: f64,
) -> DrawResult {
    let scene = &prepared.scene;
    let z_span = scene.bounds.max.z - scene.bounds.min.z;
    for ob in scene
        .world
        .obstacles
        .iter()
        .filter(|o| o.motion.is_moving() == moving)
    {
        draw_footprint(chart, ob, ob.motion.displacement(t), z_span, 1.0)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_has_256_entries_with_exact_drawing_colours() {
        let p = palette();
        assert_eq!(p.len(), 256);
        for n in ["pd", "se3", "imp", "srf", "vrf"] {
            let c = ctrl_rgb(n);
            assert!(p.contains(&[c.0, c.1, c.2]));
        }
        let mut q = Quantizer::new();
        let c = ctrl_rgb("se3");
        let i = q.index(c.0, c.1, c.2) as usize;
        assert_eq!(p[i], [c.0, c.1, c.2]);
    }

    #[test]
    fn frame_times_cover_the_duration_at_the_rate() {
        let t = frame_times(17.0, 10);
        assert_eq!(t.len(), 171);
        assert_eq!(t[170], 17.0);
        assert!(frame_times(0.05, 10).len() == 1);
    }

    #[test]
    fn changed_rect_bounds_the_difference() {
        let (w, h) = (5, 4);
        let a = vec![0u8; w * h * 3];
        let mut b = a.clone();
        assert_eq!(changed_rect(&a, &b, w, h), None);
        b[(2 * w + 3) * 3 + 1] = 9;
        b[(w + 1) * 3] = 9;
        assert_eq!(changed_rect(&a, &b, w, h), Some((1, 1, 4, 3)));
    }
}
