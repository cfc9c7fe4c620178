//! The time-series figures of thesis chapter 6: one line per controller against time, the
//! disturbance windows shaded, zero and reference lines, contacts marked.

use super::render::{
    ctrl_rgb, decimate, draw_legend, frame, padded, stroke, tick_label, DrawResult, Drawing, Glyph,
    OrMsg, DISTURBANCE, GRID, LEGEND_W, MARGIN, X_LABEL_H, Y_LABEL_W,
};
use super::{contact_starts, ReportOptions};
use crate::experiment::Prepared;
use crate::sim::{Flight, LogRow};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Which quantity a time plot shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Quantity {
    /// ‖r_r − r‖ (m).
    TrackingError,
    /// η_min (m).
    EtaMin,
    /// ‖f_r‖ (N).
    RepulsiveForce,
    /// T (N).
    Thrust,
    /// h(z) (m²).
    Cbf,
}

impl Quantity {
    /// Every quantity, in the order of the report.
    pub(crate) const ALL: [Quantity; 5] = [
        Quantity::TrackingError,
        Quantity::EtaMin,
        Quantity::RepulsiveForce,
        Quantity::Thrust,
        Quantity::Cbf,
    ];

    /// File stem.
    pub(crate) fn stem(self) -> &'static str {
        match self {
            Quantity::TrackingError => "tracking_error",
            Quantity::EtaMin => "eta_min",
            Quantity::RepulsiveForce => "repulsive_force",
            Quantity::Thrust => "thrust",
            Quantity::Cbf => "cbf",
        }
    }

    /// Figure title (without the scene name).
    pub(crate) fn title(self) -> &'static str {
        match self {
            Quantity::TrackingError => "tracking error ‖r_r − r‖",
            Quantity::EtaMin => "η_min: distance from the body to the nearest obstacle",
            Quantity::RepulsiveForce => "repulsive-force magnitude ‖f_r‖",
            Quantity::Thrust => "thrust T",
            Quantity::Cbf => "CBF h(z) = D_s² − ‖r_r − r‖²",
        }
    }

    /// Caption for the report page.
    pub(crate) fn caption(self) -> &'static str {
        match self {
            Quantity::TrackingError => {
                "Distance between the reference point and the vehicle (thesis Fig. 6.2, 6.8, 6.11)."
            }
            Quantity::EtaMin => {
                "η_min of the body box; ≤ 0 is a contact, marked where each contact starts \
                 (thesis Fig. 6.3, 6.9, 6.12)."
            }
            Quantity::RepulsiveForce => {
                "Magnitude of the virtual repulsive force; zero for controllers without one \
                 (thesis Fig. 6.4, 6.13)."
            }
            Quantity::Thrust => {
                "Applied total thrust; the dashed line is hover, m g (thesis Fig. 6.5, 6.14)."
            }
            Quantity::Cbf => {
                "Control barrier function (5.14); the vehicle is inside the safe tube while \
                 h ≥ 0 (thesis Fig. 6.6)."
            }
        }
    }

    fn y_desc(self) -> &'static str {
        match self {
            Quantity::TrackingError => "‖r_r − r‖ (m)",
            Quantity::EtaMin => "η_min (m)",
            Quantity::RepulsiveForce => "‖f_r‖ (N)",
            Quantity::Thrust => "T (N)",
            Quantity::Cbf => "h(z) (m²)",
        }
    }

    fn value(self, r: &LogRow) -> f64 {
        match self {
            Quantity::TrackingError => r.tracking_error,
            Quantity::EtaMin => r.eta_min,
            Quantity::RepulsiveForce => r.repulsive_force.length(),
            Quantity::Thrust => r.thrust,
            Quantity::Cbf => r.cbf_h,
        }
    }
}

/// One time plot, ready to draw.
pub(crate) struct TimePlot {
    title: String,
    quantity: Quantity,
    t_end: f64,
    y_range: (f64, f64),
    series: Vec<(String, Vec<(f64, f64)>)>,
    disturbances: Vec<(f64, f64)>,
    /// Horizontal reference lines (value, label).
    hlines: Vec<(f64, String)>,
    /// Contact starts (controller, t, value).
    contacts: Vec<(String, f64, f64)>,
}

impl TimePlot {
    /// The plot of `quantity` for the flights of a scene, decimated for a `width` px figure.
    pub(crate) fn new(
        quantity: Quantity,
        prepared: &Prepared,
        flights: &[Flight],
        opts: &ReportOptions,
    ) -> TimePlot {
        let t_end = flights
            .iter()
            .filter_map(|f| f.log.last().map(|r| r.t))
            .fold(prepared.reference.duration(), f64::max)
            .max(1e-3);
        let buckets = opts
            .width
            .saturating_sub(LEGEND_W + Y_LABEL_W + 2 * MARGIN)
            .max(50) as usize;
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut series = Vec::with_capacity(flights.len());
        let mut contacts = Vec::new();
        for f in flights {
            let pts: Vec<(f64, f64)> = f
                .log
                .iter()
                .map(|r| (r.t, quantity.value(r)))
                .filter(|p| p.1.is_finite())
                .collect();
            for p in &pts {
                lo = lo.min(p.1);
                hi = hi.max(p.1);
            }
            if quantity == Quantity::EtaMin {
                for i in contact_starts(&f.log) {
                    let r = &f.log[i];
                    contacts.push((f.summary.controller.clone(), r.t, r.eta_min));
                }
            }
            series.push((
                f.summary.controller.clone(),
                decimate(&pts, 0.0, t_end, buckets),
            ));
        }
        let mut hlines = Vec::new();
        match quantity {
            Quantity::EtaMin => hlines.push((0.0, "η_min = 0 (contact)".to_string())),
            Quantity::Cbf => hlines.push((0.0, "h = 0 (tube boundary)".to_string())),
            Quantity::Thrust => hlines.push((
                prepared.scene.vehicle.hover_thrust(),
                "hover m g".to_string(),
            )),
            Quantity::TrackingError | Quantity::RepulsiveForce => {}
        }
        for (v, _) in &hlines {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if matches!(quantity, Quantity::TrackingError | Quantity::RepulsiveForce) {
            lo = lo.min(0.0);
        }
        if !lo.is_finite() || !hi.is_finite() {
            lo = 0.0;
            hi = 1.0;
        }
        let y_range = padded(lo, hi, 0.05);
        TimePlot {
            title: format!("{} — {}", prepared.scene.name, quantity.title()),
            quantity,
            t_end,
            y_range,
            series,
            disturbances: prepared
                .scene
                .disturbances
                .iter()
                .map(|d| (d.start.max(0.0), d.end.min(t_end)))
                .filter(|(a, b)| b > a)
                .collect(),
            hlines,
            contacts,
        }
    }
}

impl Drawing for TimePlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (body, legend) = frame(root, &self.title)?;
        let (y0, y1) = self.y_range;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(Y_LABEL_W)
            .build_cartesian_2d(0.0..self.t_end, y0..y1)
            .msg()?;
        let fx = |v: &f64| tick_label(self.t_end, *v);
        let fy = |v: &f64| tick_label(y1 - y0, *v);
        chart
            .configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc("t (s)")
            .y_desc(self.quantity.y_desc())
            .label_style((super::render::FONT, 13))
            .axis_desc_style((super::render::FONT, 14))
            .light_line_style(WHITE)
            .bold_line_style(GRID)
            .draw()
            .msg()?;
        for &(a, b) in &self.disturbances {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, y0), (b, y1)],
                    DISTURBANCE.mix(0.25).filled(),
                )))
                .msg()?;
        }
        for (v, _) in &self.hlines {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![(0.0, *v), (self.t_end, *v)],
                    6,
                    4,
                    stroke(BLACK, 1),
                )))
                .msg()?;
        }
        for (name, pts) in &self.series {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    stroke(ctrl_rgb(name), 2),
                ))
                .msg()?;
        }
        chart
            .draw_series(
                self.contacts
                    .iter()
                    .map(|(_, t, v)| super::render::contact_element!((*t, *v))),
            )
            .msg()?;
        let mut entries: Vec<(String, Glyph)> = self
            .series
            .iter()
            .map(|(n, _)| (n.clone(), Glyph::Line(ctrl_rgb(n), 3)))
            .collect();
        for (_, label) in &self.hlines {
            entries.push((label.clone(), Glyph::Dashed(BLACK)));
        }
        if !self.disturbances.is_empty() {
            entries.push(("disturbance f_e".into(), Glyph::Fill(DISTURBANCE, 0.25)));
        }
        if !self.contacts.is_empty() {
            entries.push(("contact start".into(), Glyph::Contact));
        }
        draw_legend(&legend, &entries)
    }
}
