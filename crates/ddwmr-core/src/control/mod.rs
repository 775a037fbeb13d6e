//! The control levels, each a small pure law plus the per-wheel state it needs, and the two
//! hierarchies assembled from them ([`hierarchy`]).

pub mod average;
pub mod derivative;
pub mod flatness;
pub mod hierarchy;
pub mod kinematic;
pub mod switched;

pub use hierarchy::{Controller, ControllerConfig, ControllerKind, Measurement, Signals};
