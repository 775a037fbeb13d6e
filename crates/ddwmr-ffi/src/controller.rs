//! The controller for C: the core's `ControlTask` (hierarchy + reference robot + watchdog) over
//! an I/O adapter that the step fills from the caller's measurement and reads the command from.

use core::mem::{align_of, size_of};

use ddwmr_core::pose::Trig;
use ddwmr_core::reference::Precision;
use ddwmr_core::runtime::task::Outcome;
use ddwmr_core::sensors::{Decoder, PoseSource, RawSample};
use ddwmr_core::{
    Actuators, Command, ControlTask, ControllerConfig, Measurement, Pose, SafeCause, Scalar, Sensors,
    Watchdog,
};

use crate::config::{controller_config_v1, read_sized, DdwmrControllerConfig};
use crate::sensors::DdwmrRawSample;
use crate::{report, DdwmrError, DDWMR_ERR_NOT_INITIALISED, DDWMR_ERR_NULL, DDWMR_OK, MAGIC_CONTROLLER};

/// Bytes of `DdwmrController` storage (an upper bound for every target; the library checks it
/// at compile time, `ddwmr_controller_size()` gives the exact need of this build).
pub const DDWMR_CONTROLLER_SIZE: usize = 4096;

/// Storage for one controller, provided by the caller (static, stack or inside their own
/// struct); `ddwmr_controller_init` fills it. Copying it with memcpy copies the controller.
#[repr(C, align(16))]
pub struct DdwmrController {
    opaque: [u8; DDWMR_CONTROLLER_SIZE],
}

/// `DdwmrOutput::outcome`: the controller ran on this tick's measurement.
pub const DDWMR_RAN: u32 = 0;
/// `DdwmrOutput::outcome`: no valid measurement, within the watchdog's timeout: the previous
/// command was repeated and the controller did not run.
pub const DDWMR_HELD: u32 = 1;
/// `DdwmrOutput::outcome`: the safe state (both switches open) was output.
pub const DDWMR_SAFE: u32 = 2;

/// `DdwmrOutput::safe_cause`: not in the safe state.
pub const DDWMR_SAFE_NONE: u32 = 0;
/// Measurements missing or invalid longer than the watchdog's timeout.
pub const DDWMR_SAFE_WATCHDOG: u32 = 1;
/// The controller latched its fault (a non-finite measurement or command).
pub const DDWMR_SAFE_CONTROLLER: u32 = 2;
/// `ddwmr_controller_enter_safe_state` was called.
pub const DDWMR_SAFE_EXTERNAL: u32 = 3;

/// Saturation bit: ϑ_r clamped to [0, E].
pub const DDWMR_SAT_THETA_R: u32 = 1;
/// Saturation bit: ϑ_l clamped to [0, E].
pub const DDWMR_SAT_THETA_L: u32 = 2;
/// Saturation bit: the right duty (average hierarchy) clamped to [0, 1].
pub const DDWMR_SAT_DUTY_R: u32 = 4;
/// Saturation bit: the left duty (average hierarchy) clamped to [0, 1].
pub const DDWMR_SAT_DUTY_L: u32 = 8;
const _: () = {
    use ddwmr_core::control::hierarchy::{SAT_DUTY_L, SAT_DUTY_R, SAT_THETA_L, SAT_THETA_R};
    assert!(SAT_THETA_R as u32 == DDWMR_SAT_THETA_R && SAT_THETA_L as u32 == DDWMR_SAT_THETA_L);
    assert!(SAT_DUTY_R as u32 == DDWMR_SAT_DUTY_R && SAT_DUTY_L as u32 == DDWMR_SAT_DUTY_L);
};

/// What the controller reads each tick. Index 0 = right, 1 = left.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrMeasurement {
    /// Nonzero if this tick's sample arrived; 0 for a dropped sample (the watchdog counts it).
    /// Non-finite values count as invalid whatever this says.
    pub valid: u32,
    /// Nonzero if `sin_phi` and `cos_phi` hold sin φ and cos φ (e.g. from the plant, which
    /// carries them exactly); 0 makes the controller compute them from `phi`.
    pub has_heading_trig: u32,
    /// Robot x, m.
    pub x: f64,
    /// Robot y, m.
    pub y: f64,
    /// Heading φ, rad.
    pub phi: f64,
    /// sin φ (if `has_heading_trig`).
    pub sin_phi: f64,
    /// cos φ (if `has_heading_trig`).
    pub cos_phi: f64,
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
    /// Converter output voltages v_j, V.
    pub v: [f64; 2],
    /// Inductor currents i_j, A.
    pub i: [f64; 2],
}

impl DdwmrMeasurement {
    pub(crate) fn from_core(m: &Measurement) -> Self {
        let t = Trig::of(m.pose.phi);
        Self {
            valid: 1,
            has_heading_trig: 1,
            x: m.pose.x,
            y: m.pose.y,
            phi: m.pose.phi,
            sin_phi: t.sin,
            cos_phi: t.cos,
            omega: m.omega,
            v: m.v,
            i: m.i,
        }
    }

    pub(crate) fn to_core(self) -> Measurement {
        Measurement { pose: Pose::new(self.x, self.y, self.phi), omega: self.omega, v: self.v, i: self.i }
    }
}

/// What one step produced: the command and every intermediate signal.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrOutput {
    /// Tick k of this step (steps since init or reset).
    pub tick: u64,
    /// t_k = k·dt, s.
    pub t: f64,
    /// Switch states u_j ∈ {0, 1} to hold until the next step.
    pub u: [f64; 2],
    /// Duty cycles d_j ∈ [0, 1] for a PWM stage: the average hierarchy's u_av,j (eq. 43–44);
    /// for the switched hierarchy the switch state itself.
    pub duty: [f64; 2],
    /// `DDWMR_RAN`, `DDWMR_HELD` or `DDWMR_SAFE`.
    pub outcome: u32,
    /// `DDWMR_SAFE_*`: why the safe state is latched, `DDWMR_SAFE_NONE` if it is not.
    pub safe_cause: u32,
    /// `DDWMR_SAT_*` bits of this tick.
    pub saturation: u32,
    /// Nonzero once the safe state is latched (until `ddwmr_controller_reset`).
    pub fault: u32,
    /// Times the controller latched its fault since init.
    pub fault_count: u32,
    /// Ticks on which the previous command was repeated.
    pub held: u32,
    /// Reference pose x*, m, at t_k.
    pub x_ref: f64,
    /// Reference y*, m.
    pub y_ref: f64,
    /// Reference heading φ*, rad.
    pub phi_ref: f64,
    /// Tracking errors e1, e2, e3 (eq. 4).
    pub e: [f64; 3],
    /// Wheel speed references ω_j* (eq. 8–9), rad/s.
    pub omega_ref: [f64; 2],
    /// ω̇_j* used by the medium level, rad/s².
    pub omega_ref_dot: [f64; 2],
    /// Voltage references ϑ_j (eq. 19, clamped to [0, E]), V.
    pub theta: [f64; 2],
    /// Switched: reference currents i*_j, A. Average: duties u_av,j.
    pub low: [f64; 2],
}

/// The I/O behind the task's seam: one measurement in, one command out, per step.
#[derive(Clone, Copy, PartialEq)]
struct Slot {
    m: Option<Measurement>,
    trig: Option<Trig>,
    cmd: Command,
}

impl Sensors for Slot {
    fn read(&mut self) -> Option<Measurement> {
        self.m.take()
    }
    fn heading_trig(&self) -> Option<Trig> {
        self.trig
    }
}

impl Actuators for Slot {
    fn write(&mut self, cmd: &Command) {
        self.cmd = *cmd;
    }
}

/// The task in the precision the configuration chose.
// The variants differ by the controller's size; the caller's storage holds the larger one.
#[allow(clippy::large_enum_variant)]
enum Task {
    Double(ControlTask<Slot>),
    Single(ControlTask<Slot, f32>),
}

struct Inner {
    magic: u64,
    task: Task,
    /// Base period, ns (the watchdog's clock advances by it per step).
    period_ns: u64,
    /// The software half of the measurement chain, for `ddwmr_controller_step_raw`.
    decoder: Decoder,
    /// Whether the pose comes from odometry (the decoder's heading sin/cos are then exact).
    odometry: bool,
    /// The raw sample at rest given to `ddwmr_controller_prime_raw` (a reset restarts from it).
    rest: RawSample,
}

const _: () = assert!(size_of::<Inner>() <= DDWMR_CONTROLLER_SIZE);
const _: () = assert!(align_of::<Inner>() <= align_of::<DdwmrController>());

/// Exact bytes a controller needs in this build (at most `DDWMR_CONTROLLER_SIZE`).
#[no_mangle]
pub extern "C" fn ddwmr_controller_size() -> usize {
    size_of::<Inner>()
}

/// # Safety
/// `c` is NULL or points to a `DdwmrController` valid for reads and writes.
unsafe fn inner<'a>(c: *mut DdwmrController) -> Result<&'a mut Inner, i32> {
    if c.is_null() {
        return Err(DDWMR_ERR_NULL);
    }
    let p = c.cast::<Inner>();
    // SAFETY: `c` is valid storage, aligned for Inner (checked at compile time); the magic word
    // is read as plain bytes before anything else is trusted.
    if unsafe { core::ptr::addr_of!((*p).magic).read() } != MAGIC_CONTROLLER {
        return Err(DDWMR_ERR_NOT_INITIALISED);
    }
    // SAFETY: the magic word says `ddwmr_controller_init` wrote a valid Inner here.
    Ok(unsafe { &mut *p })
}

/// Designs the controller of `cfg` into `storage` (validating everything). On an error the
/// storage is left uninitialised, the status is returned and, if `err` is not NULL, the code,
/// the parameter's name and its value are written to it.
///
/// # Safety
/// `storage` and `cfg` are NULL or valid; `err` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_init(
    storage: *mut DdwmrController,
    cfg: *const DdwmrControllerConfig,
    err: *mut DdwmrError,
) -> i32 {
    let ok = DdwmrError::api(DDWMR_OK, "", 0.0);
    if storage.is_null() || cfg.is_null() {
        let which = if storage.is_null() { "storage" } else { "cfg" };
        // SAFETY: `err` is NULL or valid (the caller's contract).
        return unsafe { report(err, DdwmrError::api(DDWMR_ERR_NULL, which, 0.0)) };
    }
    // SAFETY: `cfg` is a valid config of `struct_size` bytes (the caller's contract).
    let built = unsafe { read_sized(cfg, DdwmrControllerConfig::paper(0), controller_config_v1()) }
        .and_then(|c| Ok((c.core_config()?, c.scalar()?, c.sensors.to_core()?, c.initial_pose)))
        .and_then(|((cc, traj, wd), scalar, sensors, p): ((ControllerConfig, _, Watchdog), Scalar, _, _)| {
            let slot = Slot { m: None, trig: None, cmd: Command::SAFE };
            let err = |e: ddwmr_core::ConfigError| DdwmrError::from_config(&e);
            let task = match scalar {
                Scalar::F64 => Task::Double(ControlTask::new(&cc, &traj, wd, slot).map_err(err)?),
                Scalar::F32 => Task::Single(ControlTask::with_precision(&cc, &traj, wd, slot).map_err(err)?),
            };
            // Rates up to 1 GHz: the period stays ≥ 1 ns (rate_hz is validated positive).
            let period_ns = libm::round(1e9 / cc.rate_hz).max(1.0) as u64;
            let start = Pose::new(p.x, p.y, p.phi);
            let decoder = Decoder::new(&sensors, &cc.rates, 1.0 / cc.rate_hz, &cc.nominal.robot, start)
                .map_err(|e| DdwmrError::from_config(&e))?;
            let odometry = sensors.pose == PoseSource::Odometry;
            let rest = RawSample::default();
            Ok(Inner { magic: MAGIC_CONTROLLER, task, period_ns, decoder, odometry, rest })
        });
    match built {
        Ok(inner) => {
            // SAFETY: `storage` is valid for writes, sized and aligned for Inner (compile-time
            // checks above).
            unsafe { storage.cast::<Inner>().write(inner) };
            // SAFETY: as above for `err`.
            unsafe { report(err, ok) }
        }
        // SAFETY: as above for `err`.
        Err(e) => unsafe { report(err, e) },
    }
}

/// One tick: reads `m`, runs the watchdog and the controller, writes the command and the
/// diagnostics to `out`. A NULL `m` counts as a dropped sample. Constant work, no allocation.
///
/// # Safety
/// `c` is NULL or an initialised controller; `m` is NULL or valid; `out` is NULL or valid for
/// writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_step(
    c: *mut DdwmrController,
    m: *const DdwmrMeasurement,
    out: *mut DdwmrOutput,
) -> i32 {
    // SAFETY: the caller's contract for `c`.
    let inner = match unsafe { inner(c) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    // SAFETY: `m` is NULL or valid (the caller's contract).
    let (meas, trig) = match unsafe { m.as_ref() } {
        Some(m) if m.valid != 0 => (
            Some(Measurement { pose: Pose::new(m.x, m.y, m.phi), omega: m.omega, v: m.v, i: m.i }),
            (m.has_heading_trig != 0).then_some(Trig { sin: m.sin_phi, cos: m.cos_phi }),
        ),
        _ => (None, None),
    };
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(run(inner, meas, trig)) };
    DDWMR_OK
}

/// One tick of the task on `meas` (None: dropped) with heading sin/cos `trig` (None: computed).
fn run(inner: &mut Inner, meas: Option<Measurement>, trig: Option<Trig>) -> DdwmrOutput {
    match &mut inner.task {
        Task::Double(t) => step(t, inner.period_ns, meas, trig),
        Task::Single(t) => step(t, inner.period_ns, meas, trig),
    }
}

/// One tick of `task` on this measurement.
#[inline]
fn step<R: Precision>(
    task: &mut ControlTask<Slot, R>,
    period_ns: u64,
    meas: Option<Measurement>,
    trig: Option<Trig>,
) -> DdwmrOutput {
    let now_ns = task.tick().wrapping_mul(period_ns);
    let io = task.io_mut();
    io.m = meas;
    io.trig = trig;
    let outcome = task.step(now_ns);
    output(task, outcome)
}

/// One tick on a raw sample from the board (`DdwmrRawSample`: counter registers, ADC codes):
/// the decoder of the configuration's `sensors` (count differences, the speed estimate,
/// odometry, codes into volts and amperes; the core's code, as in the Rust simulation) turns it
/// into the measurement, then as `ddwmr_controller_step`. A NULL `raw` or `valid` = 0 counts as
/// a dropped sample (the decoder does not advance). Call `ddwmr_controller_prime_raw` once
/// with the reading at rest first. Constant work, no allocation.
///
/// # Safety
/// `c` is NULL or an initialised controller; `raw` is NULL or valid; `out` is NULL or valid for
/// writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_step_raw(
    c: *mut DdwmrController,
    raw: *const DdwmrRawSample,
    out: *mut DdwmrOutput,
) -> i32 {
    // SAFETY: the caller's contract for `c`.
    let inner = match unsafe { inner(c) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    // SAFETY: `raw` is NULL or valid (the caller's contract).
    let (meas, trig) = match unsafe { raw.as_ref() } {
        Some(r) if r.valid != 0 => {
            let s = inner.decoder.decode(&r.to_core());
            // The tracker's sin/cos only if the board gave them; odometry's are exact.
            let exact = inner.odometry || r.has_heading_trig != 0;
            (Some(s.m), exact.then_some(s.trig))
        }
        _ => (None, None),
    };
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(run(inner, meas, trig)) };
    DDWMR_OK
}

/// Tells the decoder the raw reading at rest, before the first `ddwmr_controller_step_raw`
/// (its counter registers are where the counts start from; odometry restarts at the
/// configuration's `initial_pose`). `ddwmr_controller_reset` restarts from it too.
///
/// # Safety
/// `c` is NULL or an initialised controller; `raw` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_prime_raw(
    c: *mut DdwmrController,
    raw: *const DdwmrRawSample,
) -> i32 {
    // SAFETY: the caller's contract for `c`.
    let inner = match unsafe { inner(c) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    // SAFETY: `raw` is NULL or valid (the caller's contract).
    let Some(r) = (unsafe { raw.as_ref() }) else {
        return DDWMR_ERR_NULL;
    };
    inner.rest = r.to_core();
    inner.decoder.reset(&inner.rest);
    DDWMR_OK
}

/// Writes the measurement the controller last ran on (after decoding, for
/// `ddwmr_controller_step_raw`) to `out` (`valid` = 1, its heading's sin/cos computed).
///
/// # Safety
/// `c` is NULL or an initialised controller; `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_measurement(
    c: *mut DdwmrController,
    out: *mut DdwmrMeasurement,
) -> i32 {
    // SAFETY: the caller's contract for `c`.
    let inner = match unsafe { inner(c) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    // SAFETY: `out` is NULL or valid for writes (the caller's contract).
    let Some(o) = (unsafe { out.as_mut() }) else {
        return DDWMR_ERR_NULL;
    };
    *o = DdwmrMeasurement::from_core(match &inner.task {
        Task::Double(t) => &t.last().measurement,
        Task::Single(t) => &t.last().measurement,
    });
    DDWMR_OK
}

/// The output of the tick just run (the signals widened to `double`).
fn output<R: Precision>(task: &ControlTask<Slot, R>, outcome: Outcome) -> DdwmrOutput {
    let l = task.last();
    let s = &l.signals.to_f64();
    let pose_ref = l.pose_ref.cast::<f64>();
    let cause = match task.safe_cause() {
        None => DDWMR_SAFE_NONE,
        Some(SafeCause::Watchdog) => DDWMR_SAFE_WATCHDOG,
        Some(SafeCause::Controller) => DDWMR_SAFE_CONTROLLER,
        Some(SafeCause::External) => DDWMR_SAFE_EXTERNAL,
    };
    DdwmrOutput {
        tick: l.tick,
        t: l.t(),
        u: l.command.u,
        duty: l.command.duty,
        outcome: match outcome {
            Outcome::Ran => DDWMR_RAN,
            Outcome::Held => DDWMR_HELD,
            Outcome::Safe => DDWMR_SAFE,
        },
        safe_cause: cause,
        saturation: u32::from(s.saturation),
        fault: u32::from(s.fault || task.safe_cause().is_some()),
        fault_count: task.controller().fault_count(),
        held: u32::try_from(task.held()).unwrap_or(u32::MAX),
        x_ref: pose_ref.x,
        y_ref: pose_ref.y,
        phi_ref: pose_ref.phi,
        e: s.e,
        omega_ref: s.omega_ref,
        omega_ref_dot: s.omega_ref_dot,
        theta: s.theta,
        low: s.low,
    }
}

/// Back to tick 0 as after init (controller state, fault latch, reference robot, watchdog);
/// the configuration is kept. Constant work.
///
/// # Safety
/// `c` is NULL or an initialised controller.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_reset(c: *mut DdwmrController) -> i32 {
    // SAFETY: the caller's contract.
    match unsafe { inner(c) } {
        Ok(i) => {
            match &mut i.task {
                Task::Double(t) => {
                    t.reset();
                    t.io_mut().cmd = Command::SAFE;
                }
                Task::Single(t) => {
                    t.reset();
                    t.io_mut().cmd = Command::SAFE;
                }
            }
            i.decoder.reset(&i.rest);
            DDWMR_OK
        }
        Err(s) => s,
    }
}

/// Latches the safe state now (e.g. on a deadline miss): every later step outputs both
/// switches open until `ddwmr_controller_reset`.
///
/// # Safety
/// `c` is NULL or an initialised controller.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_enter_safe_state(c: *mut DdwmrController) -> i32 {
    // SAFETY: the caller's contract.
    match unsafe { inner(c) } {
        Ok(i) => {
            match &mut i.task {
                Task::Double(t) => t.enter_safe_state(),
                Task::Single(t) => t.enter_safe_state(),
            }
            DDWMR_OK
        }
        Err(s) => s,
    }
}
