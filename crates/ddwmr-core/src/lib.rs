//! # ddwmr-core
//!
//! The three-level hierarchical tracking controller of a differential-drive wheeled mobile
//! robot (kinematic → DC-motor flatness → Buck-converter sliding-mode/PI), the "average"
//! controller it is compared with, and an exact zero-order-hold plant, all allocation-free and
//! `no_std` unless the `std` feature is on. Equation numbers refer to the paper; conventions
//! (SI units, index 0 = right wheel, t = k·dt) and the modelling choices to `docs/model.md` in
//! the repository.
//!
//! ```
//! use ddwmr_core::{ControllerKind, Scenario, SimConfig, Simulation};
//! let mut sim = Simulation::new(SimConfig::paper(ControllerKind::Switched, 50_000.0), &Scenario::nominal()).unwrap();
//! let rec = sim.step();
//! assert_eq!(rec.tick, 0);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

// The unit tests use std (Vec, formatting) also when the library itself is built without it
// (`cargo test -p ddwmr-core --no-default-features`).
#[cfg(all(test, not(feature = "std")))]
extern crate std;

pub mod control;
pub mod error;
pub mod hash;
pub mod io;
mod math;
pub mod metrics;
pub mod names;
pub mod params;
pub mod plant;
pub mod plant_io;
pub mod pose;
pub mod real;
pub mod reference;
pub mod runtime;
pub mod scenario;
pub mod sensors;
pub mod sim;
pub mod trace;
pub mod trajectory;
pub mod wheels;

pub use control::rates::RateGroups;
pub use control::{Controller, ControllerConfig, ControllerKind, Measurement, Signals};
pub use error::{ConfigError, Reason};
pub use hash::RecordHash;
pub use io::{Actuators, Command, Pair, Sensors};
pub use math::wrap_angle;
pub use metrics::{Metrics, MetricsAccumulator};
pub use names::Named;
pub use params::{
    AverageGains, Buck, DerivativeConfig, Motor, OmegaRefDot, Params, Robot, SwitchedGains, UpperGains,
};
pub use plant::{Plant, PlantModel, PlantState, PowerStage, PowerStageStats, Rectifier};
pub use plant_io::{Drive, PlantIo};
pub use pose::Pose;
pub use real::Scalar;
pub use runtime::executor::{Clock, Counters, Executor, ExecutorConfig, ManualClock, Task, TickInfo};
pub use runtime::overrun::OverrunPolicy;
pub use runtime::task::{ControlTask, SafeCause};
pub use runtime::timing::{Histogram, TickTimes};
pub use runtime::watchdog::Watchdog;
pub use scenario::{Converter, Event, Quantity, Scenario};
pub use sensors::{AdcChannel, Encoder, MeasurementChain, Mount, PoseSource, SensorConfig, SpeedSource};
pub use sim::{AnySimulation, Record, SimConfig, Simulation};
pub use trajectory::{Segment, Trajectory};

/// Emits its items only when this crate is built without `std`. Used by the no_std check crate
/// for its `#[panic_handler]`: built alone (`cargo build -p ddwmr-nostd-check`) the handler is
/// present and any std in the dependency graph fails the link with a duplicate lang item;
/// in a whole-workspace build, where feature unification turns `std` on, it steps aside.
#[cfg(not(feature = "std"))]
#[macro_export]
macro_rules! only_without_std {
    ($($item:item)*) => { $($item)* };
}

/// See the `no_std` variant: with `std` on, the items are dropped.
#[cfg(feature = "std")]
#[macro_export]
macro_rules! only_without_std {
    ($($item:item)*) => {};
}
