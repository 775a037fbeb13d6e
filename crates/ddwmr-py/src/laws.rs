//! The core's pure control laws over equal-length 1-D float64 arrays (`ddwmr.laws`), with the
//! signals grouped the way the core's input structs group them.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use ddwmr_core as core_;
use ddwmr_core::control::{average, flatness, kinematic, switched, PiGains, Tracking};
use ddwmr_core::error::finite;
use ddwmr_core::pose::Trig;
use ddwmr_core::real::Real;
use ddwmr_core::trajectory::RefSample;
use ddwmr_core::{AverageGains, Pose, Reason, Robot, Scalar, SwitchedGains, UpperGains};

use crate::conversions::{real, reals, trajectory_from};
use crate::errors::{config_err, parse_name};
use crate::simulation::columns;

pub(crate) fn slices<'a, const N: usize>(
    arrs: &'a [PyReadonlyArray1<'a, f64>; N],
) -> PyResult<[&'a [f64]; N]> {
    let mut out: [&[f64]; N] = [&[]; N];
    for (o, a) in out.iter_mut().zip(arrs) {
        *o = a.as_slice().map_err(|_| PyValueError::new_err("arrays must be contiguous"))?;
    }
    if out.iter().any(|s| s.len() != out[0].len()) {
        return Err(PyValueError::new_err("arrays must have equal lengths"));
    }
    Ok(out)
}

fn map1<'py, const N: usize>(
    py: Python<'py>,
    arrs: [PyReadonlyArray1<'py, f64>; N],
    f: impl Fn([f64; N]) -> f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let s = slices(&arrs)?;
    let mut out = columns(1, s[0].len() as u64)?.remove(0);
    out.extend((0..s[0].len()).map(|k| f(core::array::from_fn(|q| s[q][k]))));
    Ok(PyArray1::from_vec(py, out))
}

fn map_n<'py, const N: usize, const M: usize>(
    py: Python<'py>,
    arrs: [PyReadonlyArray1<'py, f64>; N],
    f: impl Fn([f64; N]) -> [f64; M],
) -> PyResult<Bound<'py, PyTuple>> {
    let s = slices(&arrs)?;
    let mut cols = columns(M, s[0].len() as u64)?;
    for k in 0..s[0].len() {
        for (c, v) in cols.iter_mut().zip(f(core::array::from_fn(|q| s[q][k]))) {
            c.push(v);
        }
    }
    PyTuple::new(py, cols.into_iter().map(|c| PyArray1::from_vec(py, c)))
}

/// The scalar a law is evaluated in: "f64" (the default) or "f32", whose inputs and
/// coefficients are rounded to `f32`, evaluated by the same generic law the `f32` controller
/// runs, and the result widened back (exactly).
fn scalar(py: Python<'_>, precision: &str) -> PyResult<Scalar> {
    parse_name(py, precision)
}

/// `f` of the inputs rounded to `R`, widened back.
#[inline]
fn in_precision<R: Real, const N: usize, const M: usize>(
    x: [f64; N],
    f: impl Fn([R; N]) -> [R; M],
) -> [f64; M] {
    f(x.map(R::from_f64)).map(R::to_f64)
}

/// Arrays of one law's signals (equal lengths), grouped as the core's input structs group them.
type Arrays2<'py> = (PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>);
type Arrays3<'py> = (PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>);
type Arrays4<'py> = (
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
);
type Arrays6<'py> = (
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
);

/// Eq. 4 over arrays: `pose` = (x, y, φ), `reference` = (x*, y*, φ*); α = 1/K3.
#[pyfunction]
#[pyo3(signature = (pose, reference, K2, K3, precision="f64"))]
#[allow(non_snake_case)]
pub(crate) fn law_kinematic_errors<'py>(
    py: Python<'py>,
    pose: Arrays3<'py>,
    reference: Arrays3<'py>,
    K2: &Bound<'py, PyAny>,
    K3: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let (K2, K3) = (real(K2, "K2")?, real(K3, "K3")?);
    let (x, y, phi) = pose;
    let (x_ref, y_ref, phi_ref) = reference;
    let arrays = [x, y, phi, x_ref, y_ref, phi_ref];
    fn law<R: Real>([x, y, p, xr, yr, pr, k2, alpha]: [R; 8]) -> [R; 3] {
        kinematic::errors(&Pose::new(x, y, p), &Pose::new(xr, yr, pr), k2, alpha)
    }
    let alpha = 1.0 / K3;
    match scalar(py, precision)? {
        Scalar::F64 => map_n(py, arrays, |[a, b, c, d, e, f]| law([a, b, c, d, e, f, K2, alpha])),
        Scalar::F32 => map_n(py, arrays, |[a, b, c, d, e, f]| {
            in_precision::<f32, 8, 3>([a, b, c, d, e, f, K2, alpha], law)
        }),
    }
}

/// Eq. 8–9 over arrays: `e` = (e1, e2, e3), `reference` = (v_ref, ω_ref), `gains` = (K1, K2,
/// K3), `robot` = (r, l).
#[pyfunction]
#[pyo3(signature = (e, reference, gains, robot, precision="f64"))]
pub(crate) fn law_wheel_speed_refs<'py>(
    py: Python<'py>,
    e: Arrays3<'py>,
    reference: Arrays2<'py>,
    gains: &Bound<'py, PyAny>,
    robot: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let (e1, e2, e3) = e;
    let (v_ref, w_ref) = reference;
    let [k1, k2, k3] = reals(gains, "gains", ["K1", "K2", "K3"], None)?;
    let gains = kinematic::KinematicGains::new(k1, k2, k3);
    let [r, l] = reals(robot, "robot", ["r", "l"], None)?;
    let robot = Robot { r, l };
    let arrays = [e1, e2, e3, v_ref, w_ref];
    match scalar(py, precision)? {
        Scalar::F64 => map_n(py, arrays, |[a, b, c, v, w]| {
            let refs = RefSample { v, w, v_dot: 0.0, w_dot: 0.0 };
            kinematic::wheel_speed_refs([a, b, c], refs, gains, &robot)
        }),
        Scalar::F32 => {
            let (g, geo) = (gains.cast::<f32>(), kinematic::Geometry::of(&robot).cast::<f32>());
            map_n(py, arrays, |x| {
                in_precision::<f32, 5, 2>(x, |[a, b, c, v, w]| {
                    let refs = RefSample { v, w, v_dot: 0.0, w_dot: 0.0 };
                    kinematic::wheel_speed_refs_with([a, b, c], Trig::of(c), refs, g, geo)
                })
            })
        }
    }
}

/// Eq. 19 + 21 over arrays: `speed` = (ω, ω*, ω̇*, ∫(ω − ω*)), `motor` = (τ, K), `gains` =
/// (k_p, k_i).
#[pyfunction]
#[pyo3(signature = (speed, motor, gains, precision="f64"))]
pub(crate) fn law_flatness_voltage<'py>(
    py: Python<'py>,
    speed: Arrays4<'py>,
    motor: &Bound<'py, PyAny>,
    gains: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let [tau, k] = reals(motor, "motor", ["tau", "K"], None)?;
    let m = flatness::MotorCoef::new(tau, k);
    let [kp, ki] = reals(gains, "gains", ["kp", "ki"], None)?;
    let (a, b, c, d) = speed;
    fn law<R: Real>([signal, reference, reference_dot, integral, zeta, inv_phi, kp, ki]: [R; 8]) -> [R; 1] {
        let motor = flatness::MotorCoef { zeta, inv_phi };
        [flatness::voltage(
            Tracking { signal, reference, reference_dot, integral },
            motor,
            PiGains { kp, ki },
        )]
    }
    let scalar = scalar(py, precision)?;
    map1(py, [a, b, c, d], |[s, r, rd, i]| {
        let x = [s, r, rd, i, m.zeta, m.inv_phi, kp, ki];
        match scalar {
            Scalar::F64 => law(x)[0],
            Scalar::F32 => in_precision::<f32, 8, 1>(x, law)[0],
        }
    })
}

/// Eq. 29–30 over arrays: `voltage` = (v, v*, v̇*, ∫(v* − v)), `converter` = (C, R), `gains` =
/// (K_p, K_i).
#[pyfunction]
#[pyo3(signature = (voltage, converter, gains, precision="f64"))]
pub(crate) fn law_switched_current_ref<'py>(
    py: Python<'py>,
    voltage: Arrays4<'py>,
    converter: &Bound<'py, PyAny>,
    gains: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let [c, r] = reals(converter, "converter", ["C", "R"], None)?;
    let conv = switched::CurrentCoef::new(c, r);
    let [kp, ki] = reals(gains, "gains", ["Kp", "Ki"], None)?;
    let (a, b, c, d) = voltage;
    fn law<R: Real>([signal, reference, reference_dot, integral, c, inv_r, kp, ki]: [R; 8]) -> [R; 1] {
        let conv = switched::CurrentCoef { c, inv_r };
        [switched::current_ref(
            Tracking { signal, reference, reference_dot, integral },
            conv,
            PiGains { kp, ki },
        )]
    }
    let scalar = scalar(py, precision)?;
    map1(py, [a, b, c, d], |[s, r, rd, i]| {
        let x = [s, r, rd, i, conv.c, conv.inv_r, kp, ki];
        match scalar {
            Scalar::F64 => law(x)[0],
            Scalar::F32 => in_precision::<f32, 8, 1>(x, law)[0],
        }
    })
}

#[pyfunction]
pub(crate) fn law_switched_u<'py>(
    py: Python<'py>,
    i: PyReadonlyArray1<'py, f64>,
    i_star: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    map1(py, [i, i_star], |[i, is]| switched::switch(i - is, 0.0, 0.0))
}

/// Eq. 43 over arrays: `signals` = (v, v̇, v*, v̇*, v̈*, ∫(v − v*)), `converter` = (L, C, R, E),
/// `betas` = (β2, β1, β0).
#[pyfunction]
#[pyo3(signature = (signals, converter, betas, precision="f64"))]
pub(crate) fn law_average_duty<'py>(
    py: Python<'py>,
    signals: Arrays6<'py>,
    converter: &Bound<'py, PyAny>,
    betas: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let [l, c, r, e] = reals(converter, "converter", ["L", "C", "R", "E"], None)?;
    let k = average::DutyCoef::new(l, c, r, e);
    let [b2, b1, b0] = reals(betas, "betas", ["beta2", "beta1", "beta0"], None)?;
    let (a, b, c, d, e, f) = signals;
    #[allow(clippy::many_single_char_names)]
    fn law<R: Real>(x: [R; 12]) -> [R; 1] {
        let [v, v_dot, v_ref, v_ref_dot, v_ref_ddot, integral, lc_over_e, l_over_re, inv_e, b2, b1, b0] = x;
        let coef = average::DutyCoef { lc_over_e, l_over_re, inv_e };
        let input = average::DutyInput { v, v_dot, v_ref, v_ref_dot, v_ref_ddot, integral };
        [average::duty(input, &coef, average::Betas { b2, b1, b0 })]
    }
    let scalar = scalar(py, precision)?;
    map1(py, [a, b, c, d, e, f], |[v, vd, vr, vrd, vrdd, i]| {
        let x = [v, vd, vr, vrd, vrdd, i, k.lc_over_e, k.l_over_re, k.inv_e, b2, b1, b0];
        match scalar {
            Scalar::F64 => law(x)[0],
            Scalar::F32 => in_precision::<f32, 12, 1>(x, law)[0],
        }
    })
}

#[pyfunction]
pub(crate) fn law_average_gains<'py>(
    py: Python<'py>,
    a2: PyReadonlyArray1<'py, f64>,
    xi2: PyReadonlyArray1<'py, f64>,
    wn2: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    map_n(py, [a2, xi2, wn2], |[a2, xi2, wn2]| {
        let (b2, b1, b0) = AverageGains { upper: AverageGains::default().upper, a2, xi2, wn2 }.betas();
        [b2, b1, b0]
    })
}

#[pyfunction]
pub(crate) fn law_flatness_gains<'py>(
    py: Python<'py>,
    zeta1: PyReadonlyArray1<'py, f64>,
    wn1: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    map_n(py, [zeta1, wn1], |[zeta1, wn1]| {
        let (kp, ki) = UpperGains { zeta1, wn1, ..SwitchedGains::default().upper }.kp_ki();
        [kp, ki]
    })
}

/// ψ of eq. 47 at times `t` for the blend over [t0, t1] (0 before, 1 after).
#[pyfunction]
pub(crate) fn law_bezier_psi<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    t0: &Bound<'py, PyAny>,
    t1: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (t0, t1) = (real(t0, "t0")?, real(t1, "t1")?);
    finite("t0", t0).and_then(|_| finite("t1", t1)).map_err(config_err)?;
    if !(t1 > t0) || !(t1 - t0).is_finite() {
        return Err(config_err(core_::ConfigError::new("t1", t1, Reason::NotIncreasing)));
    }
    let inv = 1.0 / (t1 - t0);
    map1(py, [t], |[t]| core_::trajectory::psi(((t - t0) * inv).clamp(0.0, 1.0)).0)
}

/// (v_ref, ω_ref, v̇_ref, ω̇_ref) of a trajectory at times `t` (any order).
#[pyfunction]
pub(crate) fn law_trajectory_eval<'py>(
    py: Python<'py>,
    trajectory: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let traj = trajectory_from(trajectory)?;
    map_n(py, [t], |[t]| {
        let r = traj.eval(t);
        [r.v, r.w, r.v_dot, r.w_dot]
    })
}

#[pyfunction]
#[pyo3(signature = (u_av, state=None), text_signature = "(u_av, state=0.0)")]
pub(crate) fn law_sigma_delta<'py>(
    py: Python<'py>,
    u_av: PyReadonlyArray1<'py, f64>,
    state: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let state = crate::conversions::real_opt(state, "state")?.unwrap_or(0.0);
    let s = u_av.as_slice().map_err(|_| PyValueError::new_err("u_av must be contiguous"))?;
    let mut m = average::SigmaDelta::with_state(state);
    let mut out = columns(1, s.len() as u64)?.remove(0);
    out.extend(s.iter().map(|&d| m.step(d)));
    Ok((PyArray1::from_vec(py, out), m.state()))
}

/// Encoder counts ⌊θ·N/(2π)⌋ of wheel angles `theta` (rad) for an encoder of `counts_per_rev`
/// counts per revolution of its shaft on `mount` ("motor": behind the `gear_ratio` gearbox, or
/// "wheel"), as the 32-bit counter register holds them (wrapping modulo 2³²); returns (counts,
/// one count's angle in rad). The core's counter.
#[pyfunction]
pub(crate) fn law_encoder_counts<'py>(
    py: Python<'py>,
    theta: PyReadonlyArray1<'py, f64>,
    counts_per_rev: u32,
    mount: &str,
    gear_ratio: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    use ddwmr_core::sensors::{Counters, Encoder};
    let mount = crate::errors::parse_name(py, mount)?;
    let e = Encoder { counts_per_rev, mount, gear_ratio }.validated().map_err(config_err)?;
    let c = Counters::new(&e);
    let s = theta.as_slice().map_err(|_| PyValueError::new_err("theta must be contiguous"))?;
    let out = s.iter().map(|&t| f64::from(c.counts([t, t])[0])).collect();
    Ok((PyArray1::from_vec(py, out), e.count_angle()))
}

/// What an ADC channel (`bits`, ±`full_scale` V, `gain`, `offset`, σ = `noise`) reads for true
/// values `x` with standard normal samples `n`. The core's channel.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub(crate) fn law_adc_read<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    n: PyReadonlyArray1<'py, f64>,
    bits: u32,
    full_scale: f64,
    gain: f64,
    offset: f64,
    noise: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    use ddwmr_core::sensors::adc::{AdcChannel, Coded, Which};
    let ch =
        AdcChannel { bits, full_scale, gain, offset, noise }.validated(Which::Channel).map_err(config_err)?;
    let c = Coded::new(&ch);
    map1(py, [x, n], |[x, n]| c.read(x, n))
}

/// `count` standard normal samples of the measurement noise generator seeded with `seed`
/// (groups of four in order, as the chain draws them: v_r, v_l, i_r, i_l each tick).
#[pyfunction]
pub(crate) fn law_gaussian<'py>(py: Python<'py>, seed: u64, count: usize) -> Bound<'py, PyArray1<f64>> {
    let mut g = ddwmr_core::sensors::Gaussian::new(seed);
    let mut out = Vec::with_capacity(count + 3);
    while out.len() < count {
        out.extend(g.quad());
    }
    out.truncate(count);
    PyArray1::from_vec(py, out)
}
