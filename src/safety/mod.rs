//! Safety: the thesis's §5.5 monitor — the control barrier function (5.14) on the tracking error
//! and the sufficient conditions (5.18), (5.19), (5.21) for given gains ([`monitor`]) — and the
//! CBF-QP safety filter that goes beyond it ([`filter`], with its QP solver [`qp`] and the sensor
//! model [`sensing`]; docs/SAFETY.md states what it guarantees and under which assumptions).
//!
//! The two are configured apart, with names that do not overlap: the monitor's α1, α2, k_vd
//! ([`MonitorConfig`], `[control.safety]`) and the filter's k0, k1, d_s, … ([`FilterConfig`],
//! `[control.cbf]`).

pub mod filter;
pub mod monitor;
pub mod points;
pub mod qp;
pub mod sensing;

pub use filter::{ActuationLimits, FilterConfig, FilterReport, FilterState, SafetyFilter};
pub use monitor::{cbf, MonitorConfig, SafetyConditions};
pub use sensing::{PairLaw, PairRow, SensedPrimitive, SensingConfig, Sensor};
