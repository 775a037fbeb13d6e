//! The simulated robot for C: both drive trains (Buck converter + DC motor, exact ZOH) and the
//! pose, stepped with held switch states, so C can close the loop in simulation.

use core::mem::{align_of, size_of};

use ddwmr_core::sensors::{Hardware, RawSample};
use ddwmr_core::{Command, Plant, PlantModel, Pose};

use crate::config::{read_sized, DdwmrParams, DdwmrPose};
use crate::{
    report, DdwmrError, DDWMR_ERR_BAD_ENUM, DDWMR_ERR_NOT_INITIALISED, DDWMR_ERR_NULL, DDWMR_ERR_TOO_MANY,
    DDWMR_OK, MAGIC_PLANT,
};
use crate::{DdwmrMeasurement, DdwmrRawSample, DdwmrSensorConfig, DDWMR_ERR_NOT_POSITIVE};

/// `model`: the converter's capacitor feeds the full armature model (the default "truth").
pub const DDWMR_PLANT_COUPLED: u32 = 0;
/// `model`: the model the controllers are designed on (first-order motor driven by v).
pub const DDWMR_PLANT_DESIGN: u32 = 1;

/// Capacity of `DdwmrPlantConfig::reserve_r_scales`.
pub const DDWMR_MAX_RESERVED_SCALES: usize = 8;
const _: () = assert!(DDWMR_MAX_RESERVED_SCALES == ddwmr_core::plant::PRECOMPUTED_SCALES);

/// Bytes of `DdwmrPlant` storage (an upper bound for every target; `ddwmr_plant_size()` gives
/// the exact need of this build). Most of it is the non-ideal power stage's precomputed
/// discretisations (every topology at every reserved load scale, both wheels), which a plant
/// with an ideal stage carries too: its size is fixed, like every core type.
pub const DDWMR_PLANT_SIZE: usize = 65536;

/// Storage for one plant, provided by the caller; `ddwmr_plant_init` fills it.
#[repr(C, align(16))]
pub struct DdwmrPlant {
    opaque: [u8; DDWMR_PLANT_SIZE],
}

/// Everything the plant is built from. Fill it with `ddwmr_plant_config_default`.
/// Fields are only ever appended (see `struct_size`).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrPlantConfig {
    /// `sizeof(DdwmrPlantConfig)` as the caller was compiled (set by the default function).
    pub struct_size: u32,
    /// `DDWMR_PLANT_COUPLED` or `DDWMR_PLANT_DESIGN`.
    pub model: u32,
    /// Step rate, Hz (dt = 1 / rate_hz).
    pub rate_hz: f64,
    /// The plant's true parameters (before any `ddwmr_plant_set_scales`).
    pub truth: DdwmrParams,
    /// Pose at rest at t = 0 (and after `ddwmr_plant_reset`).
    pub initial_pose: DdwmrPose,
    /// Number of valid entries in `reserve_r_scales`.
    pub reserve_count: u32,
    /// Load factors R/R_nominal that `ddwmr_plant_set_scales` will be given: their
    /// discretisations are computed now, so the change costs a table copy in the step (the same
    /// bits as computing it then).
    pub reserve_r_scales: [f64; DDWMR_MAX_RESERVED_SCALES],
    /// Version 2: the simulated sensor hardware behind `ddwmr_plant_sense` (encoder counters,
    /// ADC converters with their noise, the sample delay) and the actuation delay
    /// `ddwmr_plant_step` applies (default: ideal).
    pub sensors: DdwmrSensorConfig,
    /// Version 2: seed of the ADC noise (the same seed gives the same samples).
    pub seed: u64,
}

const PLANT_CONFIG_V1: usize =
    core::mem::offset_of!(DdwmrPlantConfig, reserve_r_scales) + size_of::<[f64; DDWMR_MAX_RESERVED_SCALES]>();

/// The plant's signals now. Index 0 = right, 1 = left.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrPlantState {
    /// Ticks stepped since init or reset.
    pub tick: u64,
    /// t = tick·dt, s.
    pub t: f64,
    /// Robot x, m.
    pub x: f64,
    /// Robot y, m.
    pub y: f64,
    /// Heading φ, rad.
    pub phi: f64,
    /// sin φ, carried along with the pose (exact, no libm call).
    pub sin_phi: f64,
    /// cos φ.
    pub cos_phi: f64,
    /// Inductor currents i_j, A.
    pub i: [f64; 2],
    /// Converter output voltages v_j, V.
    pub v: [f64; 2],
    /// Armature currents i_a,j, A (0 for the design model).
    pub ia: [f64; 2],
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
    /// Load factors R_j / R_nominal in force.
    pub r_scale: [f64; 2],
    /// Supply factors E_j / E_nominal in force.
    pub e_scale: [f64; 2],
}

struct Inner {
    magic: u64,
    plant: Plant,
    initial: Pose,
    tick: u64,
    /// The simulated sensors and latencies.
    hardware: Hardware,
    /// Their reading at rest (until the first sample comes through the sample delay).
    rest: RawSample,
}

const _: () = assert!(size_of::<Inner>() <= DDWMR_PLANT_SIZE);
const _: () = assert!(align_of::<Inner>() <= align_of::<DdwmrPlant>());

/// Exact bytes a plant needs in this build (at most `DDWMR_PLANT_SIZE`).
#[no_mangle]
pub extern "C" fn ddwmr_plant_size() -> usize {
    size_of::<Inner>()
}

fn paper_config() -> DdwmrPlantConfig {
    DdwmrPlantConfig {
        struct_size: size_of::<DdwmrPlantConfig>() as u32,
        model: DDWMR_PLANT_COUPLED,
        rate_hz: 50_000.0,
        truth: ddwmr_core::Params::default().into(),
        initial_pose: DdwmrPose { x: 0.0, y: 0.0, phi: 0.0 },
        reserve_count: 0,
        reserve_r_scales: [1.0; DDWMR_MAX_RESERVED_SCALES],
        sensors: (&ddwmr_core::sensors::SensorConfig::ideal()).into(),
        seed: 0,
    }
}

/// # Safety
/// `p` is NULL or points to a `DdwmrPlant` valid for reads and writes.
unsafe fn inner<'a>(p: *mut DdwmrPlant) -> Result<&'a mut Inner, i32> {
    if p.is_null() {
        return Err(DDWMR_ERR_NULL);
    }
    let q = p.cast::<Inner>();
    // SAFETY: valid, aligned storage; the magic word is checked before the rest is trusted.
    if unsafe { core::ptr::addr_of!((*q).magic).read() } != MAGIC_PLANT {
        return Err(DDWMR_ERR_NOT_INITIALISED);
    }
    // SAFETY: `ddwmr_plant_init` wrote a valid Inner here.
    Ok(unsafe { &mut *q })
}

/// Fills `cfg` with the paper's plant: coupled model, nominal parameters, 50 kHz, at rest at the
/// origin, nothing reserved; and sets `struct_size`. A NULL `cfg` is ignored.
///
/// # Safety
/// `cfg` is NULL or valid for writing a `DdwmrPlantConfig`.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_config_default(cfg: *mut DdwmrPlantConfig) {
    // SAFETY: the caller's contract.
    if let Some(out) = unsafe { cfg.as_mut() } {
        *out = paper_config();
    }
}

/// Builds the plant of `cfg` into `storage` (validating everything); errors as for
/// `ddwmr_controller_init`.
///
/// # Safety
/// `storage` and `cfg` are NULL or valid; `err` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_init(
    storage: *mut DdwmrPlant,
    cfg: *const DdwmrPlantConfig,
    err: *mut DdwmrError,
) -> i32 {
    if storage.is_null() || cfg.is_null() {
        let which = if storage.is_null() { "storage" } else { "cfg" };
        // SAFETY: `err` is NULL or valid (the caller's contract).
        return unsafe { report(err, DdwmrError::api(DDWMR_ERR_NULL, which, 0.0)) };
    }
    // SAFETY: `cfg` is a valid config of `struct_size` bytes (the caller's contract).
    let built = unsafe { read_sized(cfg, paper_config(), PLANT_CONFIG_V1) }.and_then(build);
    let e = match built {
        Ok(inner) => {
            // SAFETY: `storage` is valid for writes, sized and aligned for Inner.
            unsafe { storage.cast::<Inner>().write(inner) };
            DdwmrError::api(DDWMR_OK, "", 0.0)
        }
        Err(e) => e,
    };
    // SAFETY: as above for `err`.
    unsafe { report(err, e) }
}

fn build(c: DdwmrPlantConfig) -> Result<Inner, DdwmrError> {
    let model = match c.model {
        DDWMR_PLANT_COUPLED => PlantModel::Coupled,
        DDWMR_PLANT_DESIGN => PlantModel::Design,
        other => return Err(DdwmrError::api(DDWMR_ERR_BAD_ENUM, "model", f64::from(other))),
    };
    let p = c.initial_pose;
    for (name, v) in [("initial_pose.x", p.x), ("initial_pose.y", p.y), ("initial_pose.phi", p.phi)] {
        if !v.is_finite() {
            return Err(DdwmrError::api(crate::DDWMR_ERR_NOT_FINITE, name, v));
        }
    }
    let n = c.reserve_count as usize;
    let Some(scales) = c.reserve_r_scales.get(..n) else {
        return Err(DdwmrError::api(DDWMR_ERR_TOO_MANY, "reserve_r_scales", f64::from(c.reserve_count)));
    };
    if let Some(bad) = scales.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(DdwmrError::api(DDWMR_ERR_NOT_POSITIVE, "reserve_r_scales", *bad));
    }
    let initial = Pose::new(p.x, p.y, p.phi);
    let mut plant =
        Plant::new(model, c.truth.to_core(), c.rate_hz, initial).map_err(|e| DdwmrError::from_config(&e))?;
    for r in scales {
        plant.reserve_load_scale(*r);
    }
    let mut hardware =
        Hardware::new(&c.sensors.to_core()?, c.seed).map_err(|e| DdwmrError::from_config(&e))?;
    let rest = hardware.reset(&plant.state(), plant.heading_trig(), plant.wheel_angles());
    Ok(Inner { magic: MAGIC_PLANT, plant, initial, tick: 0, hardware, rest })
}

/// Advances one tick with switch states `u_r`, `u_l` held over it (clamped to [0, 1], a
/// fraction acting as an averaged switch; NaN counts as open). Constant work.
///
/// # Safety
/// `p` is NULL or an initialised plant.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_step(p: *mut DdwmrPlant, u_r: f64, u_l: f64) -> i32 {
    // SAFETY: the caller's contract.
    match unsafe { inner(p) } {
        Ok(i) => {
            // With an actuation delay, the switch states of that many steps ago.
            let u = i.hardware.actuate(Command { u: [u_r, u_l], duty: [u_r, u_l] }).u;
            i.plant.step(u);
            i.tick = i.tick.wrapping_add(1);
            DDWMR_OK
        }
        Err(s) => s,
    }
}

/// Sets the load (R) and supply (E) of each converter as factors of the nominal values, from
/// the next step on. Non-finite or non-positive R factors are ignored; a non-finite or negative
/// E factor counts as 0 (supply lost). NULL arrays leave that quantity unchanged.
///
/// # Safety
/// `p` is NULL or an initialised plant; `r_scale` and `e_scale` are NULL or point to 2 doubles.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_set_scales(
    p: *mut DdwmrPlant,
    r_scale: *const f64,
    e_scale: *const f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let i = match unsafe { inner(p) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    let (r_now, e_now) = i.plant.scales();
    // SAFETY: NULL or 2 readable doubles (the caller's contract).
    let r = unsafe { r_scale.cast::<[f64; 2]>().as_ref() }.copied().unwrap_or(r_now);
    // SAFETY: as above.
    let e = unsafe { e_scale.cast::<[f64; 2]>().as_ref() }.copied().unwrap_or(e_now);
    i.plant.set_scales(r, e);
    DDWMR_OK
}

/// Writes the plant's signals now to `out`.
///
/// # Safety
/// `p` is NULL or an initialised plant; `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_state(p: *mut DdwmrPlant, out: *mut DdwmrPlantState) -> i32 {
    // SAFETY: the caller's contract.
    let i = match unsafe { inner(p) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    let s = i.plant.state();
    let trig = i.plant.heading_trig();
    let (r_scale, e_scale) = i.plant.scales();
    let st = DdwmrPlantState {
        tick: i.tick,
        t: i.tick as f64 * i.plant.dt(),
        x: s.pose.x,
        y: s.pose.y,
        phi: s.pose.phi,
        sin_phi: trig.sin,
        cos_phi: trig.cos,
        i: s.i,
        v: s.v,
        ia: s.ia,
        omega: s.omega,
        r_scale,
        e_scale,
    };
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(st) };
    DDWMR_OK
}

/// Writes what a controller measures now (pose with its exact sin/cos, ω, v, i; `valid` = 1) to
/// `out`: the sensors of a simulated loop.
///
/// # Safety
/// `p` is NULL or an initialised plant; `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_measure(p: *mut DdwmrPlant, out: *mut DdwmrMeasurement) -> i32 {
    // SAFETY: the caller's contract.
    let i = match unsafe { inner(p) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    let s = i.plant.state();
    let trig = i.plant.heading_trig();
    let m = DdwmrMeasurement {
        valid: 1,
        has_heading_trig: 1,
        x: s.pose.x,
        y: s.pose.y,
        phi: s.pose.phi,
        sin_phi: trig.sin,
        cos_phi: trig.cos,
        omega: s.omega,
        v: s.v,
        i: s.i,
    };
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(m) };
    DDWMR_OK
}

/// Back to rest at the initial pose with nominal R and E (reserved discretisations are kept).
///
/// # Safety
/// `p` is NULL or an initialised plant.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_reset(p: *mut DdwmrPlant) -> i32 {
    // SAFETY: the caller's contract.
    match unsafe { inner(p) } {
        Ok(i) => {
            i.plant.reset(i.initial);
            i.tick = 0;
            i.rest = i.hardware.reset(&i.plant.state(), i.plant.heading_trig(), i.plant.wheel_angles());
            DDWMR_OK
        }
        Err(s) => s,
    }
}

/// Samples the plant now through its simulated sensor hardware (`DdwmrPlantConfig::sensors`)
/// and writes the raw sample the board's software receives on this tick (that of
/// `sample_delay` ticks ago) to `out`: what `ddwmr_controller_step_raw` takes. Once per tick,
/// before `ddwmr_plant_step` (the noise generator and the delay line advance with each call).
///
/// # Safety
/// `p` is NULL or an initialised plant; `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_sense(p: *mut DdwmrPlant, out: *mut DdwmrRawSample) -> i32 {
    // SAFETY: the caller's contract.
    let i = match unsafe { inner(p) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    let pl = &i.plant;
    let raw = i.hardware.sense(&pl.state(), pl.heading_trig(), pl.wheel_angles(), pl.wheel_increments());
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(DdwmrRawSample::from_core(&raw)) };
    DDWMR_OK
}

/// Writes the sensors' reading of the plant at rest (no noise) to `out`: what
/// `ddwmr_controller_prime_raw` takes before the first step, and again after a reset.
///
/// # Safety
/// `p` is NULL or an initialised plant; `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_plant_rest_sample(p: *mut DdwmrPlant, out: *mut DdwmrRawSample) -> i32 {
    // SAFETY: the caller's contract.
    let i = match unsafe { inner(p) } {
        Ok(i) => i,
        Err(s) => return s,
    };
    if out.is_null() {
        return DDWMR_ERR_NULL;
    }
    // SAFETY: `out` is valid for writes (checked non-NULL; the caller's contract).
    unsafe { out.write(DdwmrRawSample::from_core(&i.rest)) };
    DDWMR_OK
}
