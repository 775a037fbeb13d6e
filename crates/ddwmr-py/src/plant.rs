//! The open-loop plant (`ddwmr.Plant`).

use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core as core_;
use ddwmr_core::{Pose, Reason};

use crate::conversions::{array_error, params_from, plant_model, pose_from, real, reals};
use crate::errors::config_err;
use crate::gil::detached_slices;
use crate::simulation::{columns, to_dict};

pub(crate) const PLANT_SIGNALS: [&str; 16] = [
    "t", "x", "y", "phi", "omega_r", "omega_l", "v_r", "v_l", "i_r", "i_l", "ia_r", "ia_l", "vc_r", "vc_l",
    "theta_r", "theta_l",
];

fn plant_values(t: f64, p: &core_::Plant) -> [f64; 16] {
    let (s, th) = (p.state(), p.wheel_angles());
    [
        t, s.pose.x, s.pose.y, s.pose.phi, s.omega[0], s.omega[1], s.v[0], s.v[1], s.i[0], s.i[1], s.ia[0],
        s.ia[1], s.vc[0], s.vc[1], th[0], th[1],
    ]
}

/// The open-loop plant (see `ddwmr.Plant`).
#[pyclass(module = "ddwmr._ddwmr", subclass)]
pub(crate) struct Plant {
    plant: core_::Plant,
    initial_pose: Pose,
    tick: u64,
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (model, params, rate_hz, initial_pose, power_stage=None))]
    fn new(
        model: &str,
        params: &Bound<'_, PyAny>,
        rate_hz: &Bound<'_, PyAny>,
        initial_pose: &Bound<'_, PyAny>,
        power_stage: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let rate_hz = real(rate_hz, "rate_hz")?;
        let pose = pose_from(initial_pose)?;
        let stage = crate::power_stage::optional(power_stage)?;
        let model = plant_model(params.py(), model)?;
        let plant =
            core_::Plant::with_power_stage(model, params_from(params, "params")?, stage, rate_hz, pose)
                .map_err(config_err)?;
        Ok(Self { plant, initial_pose: pose, tick: 0 })
    }

    /// Sets both wheels' states, each a (right, left) pair: inductor currents i [A], capacitor
    /// voltages vc [V], armature currents ia [A], wheel speeds omega [rad/s].
    fn set_state(
        &mut self,
        i: &Bound<'_, PyAny>,
        vc: &Bound<'_, PyAny>,
        ia: &Bound<'_, PyAny>,
        omega: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let i = reals(i, "state.i", ["state.i[0]", "state.i[1]"], None)?;
        let vc = reals(vc, "state.vc", ["state.vc[0]", "state.vc[1]"], None)?;
        let ia = reals(ia, "state.ia", ["state.ia[0]", "state.ia[1]"], None)?;
        let omega = reals(omega, "state.omega", ["state.omega[0]", "state.omega[1]"], None)?;
        self.plant.set_state(i, vc, ia, omega).map_err(config_err)
    }

    /// The diode stage's counters since construction or reset, {name: (right, left)}; None for
    /// a synchronous stage.
    fn power_stage_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        crate::power_stage::stats_dict(py, self.plant.power_stage_stats())
    }

    /// One tick with switch states (u_r, u_l) ∈ [0, 1] held; returns the new state as a dict.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u_r: &Bound<'py, PyAny>,
        u_l: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (u_r, u_l) = (real(u_r, "u_r")?, real(u_l, "u_l")?);
        for (name, u) in [("u_r", u_r), ("u_l", u_l)] {
            if !(0.0..=1.0).contains(&u) {
                return Err(config_err(core_::ConfigError::new(name, u, Reason::NotInUnitInterval)));
            }
        }
        self.plant.step([u_r, u_l]);
        self.tick += 1;
        self.state(py)
    }

    /// The current state as a dict of floats.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let v = plant_values(self.time(), &self.plant);
        for (k, x) in PLANT_SIGNALS.iter().zip(v) {
            d.set_item(k, x)?;
        }
        Ok(d)
    }

    /// Steps through `u`, an (n, 2) float64 array of switch states in [0, 1] (read in place,
    /// whatever its strides: a `numpy.broadcast_to` view is not copied); returns n + 1 samples,
    /// the current state first. The trace is reserved up front (MemoryError when it does not
    /// fit); Ctrl-C stops it between two ticks (KeyboardInterrupt, the plant stays at the tick
    /// reached).
    fn run<'py>(&mut self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let arr: PyReadonlyArray2<'py, f64> = match u.extract() {
            Ok(a) => a,
            Err(_) => return Err(array_error(u, 2)),
        };
        let view = arr.as_array();
        if view.ncols() != 2 {
            return Err(PyValueError::new_err(format!("u must have shape (n, 2), got {:?}", arr.shape())));
        }
        if let Some((k, x)) = view.iter().enumerate().find(|(_, x)| !(0.0..=1.0).contains(*x)) {
            let side = ["u_r", "u_l"][k % 2];
            return Err(config_err(core_::ConfigError::at(side, k / 2, *x, Reason::NotInUnitInterval)));
        }
        let n = view.nrows();
        let mut cols = columns(PLANT_SIGNALS.len(), n as u64 + 1)?;
        let Self { plant, tick, .. } = self;
        let dt = plant.dt();
        let push = |cols: &mut Vec<Vec<f64>>, t: f64, p: &core_::Plant| {
            for (c, v) in cols.iter_mut().zip(plant_values(t, p)) {
                c.push(v);
            }
        };
        push(&mut cols, *tick as f64 * dt, plant);
        let mut row = 0;
        let done = detached_slices(py, n as u64, |m| {
            for _ in 0..m {
                plant.step([view[(row, 0)], view[(row, 1)]]);
                row += 1;
                *tick += 1;
                push(&mut cols, *tick as f64 * dt, plant);
            }
        });
        done.map_err(|(e, _)| e)?;
        to_dict(py, &PLANT_SIGNALS, cols)
    }

    /// Sets R and E of each converter as factors of the nominal values.
    // pyo3 would render the tuple defaults as `...` in the text signature; spelled out, they are
    // what `inspect.signature` (and stubtest) see.
    #[pyo3(signature = (R=None, E=None), text_signature = "(self, /, R=(1.0, 1.0), E=(1.0, 1.0))")]
    #[allow(non_snake_case)]
    fn set_scales(&mut self, R: Option<&Bound<'_, PyAny>>, E: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let pair = |v: Option<&Bound<'_, PyAny>>, name: &'static str| match v {
            Some(v) if !v.is_none() => reals(v, name, [name, name], None),
            _ => Ok([1.0; 2]),
        };
        let (r, e) = (pair(R, "R")?, pair(E, "E")?);
        self.plant.set_scales_checked(r, e).map_err(config_err)
    }

    /// Back to rest at the initial pose, nominal R and E, t = 0.
    fn reset(&mut self) {
        self.plant.reset(self.initial_pose);
        self.tick = 0;
    }

    /// Ticks stepped.
    #[getter]
    fn tick(&self) -> u64 {
        self.tick
    }

    /// t = tick·dt, s.
    #[getter]
    fn time(&self) -> f64 {
        self.tick as f64 * self.plant.dt()
    }

    /// Base step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.plant.dt()
    }
}
