//! `ddwmr._ddwmr`: Python bindings of `ddwmr-core`. Thin on purpose: conversions, error mapping
//! and array plumbing only; every equation lives in the core. The user-facing value classes
//! (Params, gains, Trajectory, Scenario…) are Python dataclasses in `python/ddwmr/config.py`,
//! validated by the `check_*` functions here; the classes that step (Simulation, Plant) are Rust.
//!
//! One module per topic: [`errors`] (the one mapping of core errors), [`conversions`] (Python
//! value classes to core types), [`validation`], [`simulation`], [`plant`], [`laws`],
//! [`metrics`], [`power_stage`], [`sensors`], [`realtime`]; [`gil`] holds the one helper that releases the GIL for long work.

mod conversions;
mod errors;
mod gil;
mod laws;
mod metrics;
mod plant;
mod power_stage;
mod realtime;
mod sensors;
mod simulation;
mod validation;

/// The compiled core of the `ddwmr` package (import from `ddwmr`, not from here).
#[pyo3::pymodule]
mod _ddwmr {
    use pyo3::prelude::*;

    #[pymodule_export]
    use super::errors::{_panic_for_test, ConfigError};
    #[pymodule_export]
    use super::laws::{
        law_adc_read, law_average_duty, law_average_gains, law_bezier_psi, law_encoder_counts,
        law_flatness_gains, law_flatness_voltage, law_gaussian, law_kinematic_errors, law_sigma_delta,
        law_switched_current_ref, law_switched_u, law_trajectory_eval, law_wheel_speed_refs,
    };
    #[pymodule_export]
    use super::metrics::compute_metrics;
    #[pymodule_export]
    use super::plant::Plant;
    #[pymodule_export]
    use super::power_stage::check_power_stage;
    #[pymodule_export]
    use super::sensors::{check_adc, check_sensors};
    #[pymodule_export]
    use super::simulation::{decimate, record_hash, Record, Simulation, TraceChunks, TraceDecimator};
    #[pymodule_export]
    use super::validation::{
        builtin_events, check_average_gains, check_buck, check_event, check_events, check_motor, check_name,
        check_params, check_scenario, check_switched_gains, check_trajectory, defaults,
    };

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("SIGNALS", super::simulation::SIGNALS.to_vec())?;
        m.add("TRACE_SIGNALS", ddwmr_core::trace::COLUMNS.to_vec())?;
        m.add("MAX_STEPS", ddwmr_core::scenario::MAX_TICKS)?;
        m.add("PLANT_SIGNALS", super::plant::PLANT_SIGNALS.to_vec())?;
        for (name, values) in super::validation::names() {
            m.add(name, pyo3::types::PyTuple::new(m.py(), values)?)?;
        }
        super::realtime::register(m)?;
        super::errors::init_class(m.py())
    }
}
