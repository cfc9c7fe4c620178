//! The Gymnasium environment's core (placeholder).
use pyo3::prelude::*;

/// placeholder
#[pyclass(module = "quadnav")]
pub struct EnvCore {}
