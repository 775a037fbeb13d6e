//! Plain C configuration structs and their conversion to the core's validated types.

use core::mem::size_of;

use ddwmr_core::params::{AverageGains, Buck, DerivativeConfig, Motor, OmegaRefDot, Params, Robot};
use ddwmr_core::params::{SwitchedGains, UpperGains};
use ddwmr_core::trajectory::{Segment, Trajectory, MAX_SEGMENTS};
use ddwmr_core::{ControllerConfig, ControllerKind, RateGroups, Scalar, Watchdog};

use crate::{DdwmrError, DDWMR_ERR_BAD_ENUM, DDWMR_ERR_STRUCT_SIZE, DDWMR_ERR_TOO_MANY};

/// `kind`: sliding mode + PI on the converters (the paper's controller).
pub const DDWMR_SWITCHED: u32 = 0;
/// `kind`: average flatness control + sigma-delta (the paper's baseline).
pub const DDWMR_AVERAGE: u32 = 1;

/// `omega_ref_dot`: ω̇* by a dirty derivative of ω* (the default).
pub const DDWMR_OMEGA_REF_DOT_DIRTY: u32 = 0;
/// `omega_ref_dot`: ω̇* analytic (eq. 5 differentiated).
pub const DDWMR_OMEGA_REF_DOT_ANALYTIC: u32 = 1;

/// `precision`: the controller computes in double precision (the default).
pub const DDWMR_PRECISION_F64: u32 = 0;
/// `precision`: the controller and its reference robot compute in single precision, for cores
/// whose FPU is single precision only (Cortex-M4F, M33); the measurement and the output stay
/// `double` (rounded in, widened out).
pub const DDWMR_PRECISION_F32: u32 = 1;

/// Capacity of `DdwmrControllerConfig::segments`.
pub const DDWMR_MAX_SEGMENTS: usize = 32;
const _: () = assert!(DDWMR_MAX_SEGMENTS == MAX_SEGMENTS);

/// Robot geometry.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrRobot {
    /// Wheel radius r, m.
    pub r: f64,
    /// Half the distance between the wheels l (track = 2l), m.
    pub l: f64,
}

/// A DC motor (wheel side, gearbox included): the first-order fit (τ, K) of eq. 12–16 and the
/// armature constants; viscous friction b and inertia J are derived from them (eq. 14).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrMotor {
    /// Time constant τ, s.
    pub tau: f64,
    /// Static gain K, (rad/s)/V.
    pub k: f64,
    /// Back-EMF constant k_e, V·s/rad.
    pub ke: f64,
    /// Torque constant k_m, N·m/A.
    pub km: f64,
    /// Armature resistance R_a, Ω.
    pub ra: f64,
    /// Armature inductance L_a, H.
    pub la: f64,
}

/// A DC/DC Buck converter (eq. 26–27).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrBuck {
    /// Inductance L, H.
    pub l: f64,
    /// Output capacitance C, F.
    pub c: f64,
    /// Load resistance R, Ω.
    pub r: f64,
    /// Supply voltage E, V.
    pub e: f64,
}

/// Everything physical. Index 0 = right, 1 = left.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrParams {
    /// Geometry.
    pub robot: DdwmrRobot,
    /// Motors [right, left].
    pub motor: [DdwmrMotor; 2],
    /// Converters [right, left].
    pub buck: [DdwmrBuck; 2],
}

/// High- and medium-level gains (eq. 8–9 and the flatness controller's pole placement).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrUpperGains {
    /// k1 of eq. 8.
    pub k1: f64,
    /// k2 of eq. 8.
    pub k2: f64,
    /// k3 of eq. 8.
    pub k3: f64,
    /// Damping ζ1 of the medium level.
    pub zeta1: f64,
    /// Natural frequency ω_n1 of the medium level, rad/s.
    pub wn1: f64,
}

/// One trajectory segment over [t0, t1]: v_ref blends v0 → v1 and ω_ref blends w0 → w1
/// (eq. 47).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrSegment {
    /// Start time, s.
    pub t0: f64,
    /// End time, s.
    pub t1: f64,
    /// v_ref at t0, m/s.
    pub v0: f64,
    /// v_ref at t1, m/s.
    pub v1: f64,
    /// ω_ref at t0, rad/s.
    pub w0: f64,
    /// ω_ref at t1, rad/s.
    pub w1: f64,
}

/// A robot pose.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrPose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading φ, rad.
    pub phi: f64,
}

/// Everything the controller is built from. Fill it with `ddwmr_controller_config_default`,
/// then change what differs. Fields are only ever appended (see `struct_size`).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrControllerConfig {
    /// `sizeof(DdwmrControllerConfig)` as the caller was compiled (set by the default
    /// function). The library reads that many bytes and keeps defaults for fields appended
    /// after them by a newer version.
    pub struct_size: u32,
    /// `DDWMR_SWITCHED` or `DDWMR_AVERAGE`.
    pub kind: u32,
    /// Base rate, Hz (the step is called at this rate; t = k / rate_hz).
    pub rate_hz: f64,
    /// Nominal parameters the controller is designed from.
    pub nominal: DdwmrParams,
    /// Switched hierarchy: high/medium gains.
    pub switched_upper: DdwmrUpperGains,
    /// Switched hierarchy: PI proportional gain of the voltage loop.
    pub switched_kp: f64,
    /// Switched hierarchy: PI integral gain of the voltage loop.
    pub switched_ki: f64,
    /// Switched hierarchy: hysteresis of the sliding-mode switch, A (0 = none).
    pub switched_hysteresis: f64,
    /// Average hierarchy: high/medium gains.
    pub average_upper: DdwmrUpperGains,
    /// Average hierarchy: a2 of the low level.
    pub average_a2: f64,
    /// Average hierarchy: ξ2 of the low level.
    pub average_xi2: f64,
    /// Average hierarchy: ω_n2 of the low level, rad/s.
    pub average_wn2: f64,
    /// Dirty-derivative time constant, s.
    pub td: f64,
    /// `DDWMR_OMEGA_REF_DOT_DIRTY` or `DDWMR_OMEGA_REF_DOT_ANALYTIC`.
    pub omega_ref_dot: u32,
    /// Rate-group divisors of the high, medium and low levels (1 = every tick).
    pub rate_divisor: [u32; 3],
    /// Rate-group phases (ticks), each below its divisor.
    pub rate_phase: [u32; 3],
    /// Watchdog: the safe state latches once no valid measurement arrived for this long, s.
    /// Until then the previous command is held.
    pub watchdog_timeout_s: f64,
    /// Number of valid entries in `segments` (1 … `DDWMR_MAX_SEGMENTS`).
    pub segment_count: u32,
    /// The trajectory: contiguous segments (default: the paper's Table 1, 16.8 s).
    pub segments: [DdwmrSegment; DDWMR_MAX_SEGMENTS],
    /// `DDWMR_PRECISION_F64` (the default) or `DDWMR_PRECISION_F32` (appended after version 1:
    /// a caller compiled against version 1 gets double precision).
    pub precision: u32,
    /// Appended after version 1: the measurement chain whose raw samples
    /// `ddwmr_controller_step_raw` decodes (default: ideal, the raw sample's values in SI units
    /// are the measurement).
    pub sensors: crate::DdwmrSensorConfig,
    /// Appended after version 1: where the robot starts (the odometry's start pose; default the
    /// origin).
    pub initial_pose: DdwmrPose,
}

/// Smallest `struct_size` accepted: where version 1 ends (its last field, `segments`). Fields
/// appended later lie beyond it; an older caller's struct is exactly this long.
const CONTROLLER_CONFIG_V1: usize =
    core::mem::offset_of!(DdwmrControllerConfig, segments) + size_of::<[DdwmrSegment; DDWMR_MAX_SEGMENTS]>();

impl From<Robot> for DdwmrRobot {
    fn from(r: Robot) -> Self {
        Self { r: r.r, l: r.l }
    }
}

impl From<Motor> for DdwmrMotor {
    fn from(m: Motor) -> Self {
        Self { tau: m.tau, k: m.k, ke: m.ke, km: m.km, ra: m.ra, la: m.la }
    }
}

impl From<Buck> for DdwmrBuck {
    fn from(b: Buck) -> Self {
        Self { l: b.l, c: b.c, r: b.r, e: b.e }
    }
}

impl From<Params> for DdwmrParams {
    fn from(p: Params) -> Self {
        Self { robot: p.robot.into(), motor: p.motor.map(Into::into), buck: p.buck.map(Into::into) }
    }
}

impl DdwmrParams {
    /// The core's parameters; b and J are derived when they are validated.
    pub(crate) fn to_core(self) -> Params {
        let m = |m: DdwmrMotor| Motor {
            tau: m.tau,
            k: m.k,
            ke: m.ke,
            km: m.km,
            ra: m.ra,
            la: m.la,
            b: 0.0,
            j: 0.0,
        };
        let b = |b: DdwmrBuck| Buck { l: b.l, c: b.c, r: b.r, e: b.e };
        Params {
            robot: Robot { r: self.robot.r, l: self.robot.l },
            motor: self.motor.map(m),
            buck: self.buck.map(b),
        }
    }
}

impl From<UpperGains> for DdwmrUpperGains {
    fn from(g: UpperGains) -> Self {
        Self { k1: g.k1, k2: g.k2, k3: g.k3, zeta1: g.zeta1, wn1: g.wn1 }
    }
}

impl DdwmrUpperGains {
    fn to_core(self) -> UpperGains {
        UpperGains { k1: self.k1, k2: self.k2, k3: self.k3, zeta1: self.zeta1, wn1: self.wn1 }
    }
}

impl From<Segment> for DdwmrSegment {
    fn from(s: Segment) -> Self {
        Self { t0: s.t0, t1: s.t1, v0: s.v0, v1: s.v1, w0: s.w0, w1: s.w1 }
    }
}

const ZERO_SEGMENT: DdwmrSegment = DdwmrSegment { t0: 0.0, t1: 0.0, v0: 0.0, v1: 0.0, w0: 0.0, w1: 0.0 };

impl DdwmrControllerConfig {
    /// The paper's configuration for `kind` at 50 kHz, tracking Table 1, watchdog 5 ms.
    pub(crate) fn paper(kind: u32) -> Self {
        let c = ControllerConfig::default();
        let traj = Trajectory::paper();
        let mut segments = [ZERO_SEGMENT; DDWMR_MAX_SEGMENTS];
        for (dst, src) in segments.iter_mut().zip(traj.segments()) {
            *dst = (*src).into();
        }
        Self {
            struct_size: size_of::<Self>() as u32,
            kind,
            rate_hz: c.rate_hz,
            nominal: c.nominal.into(),
            switched_upper: c.switched.upper.into(),
            switched_kp: c.switched.kp,
            switched_ki: c.switched.ki,
            switched_hysteresis: c.switched.hysteresis,
            average_upper: c.average.upper.into(),
            average_a2: c.average.a2,
            average_xi2: c.average.xi2,
            average_wn2: c.average.wn2,
            td: c.derivatives.td,
            omega_ref_dot: match c.derivatives.omega_ref_dot {
                OmegaRefDot::Dirty => DDWMR_OMEGA_REF_DOT_DIRTY,
                OmegaRefDot::Analytic => DDWMR_OMEGA_REF_DOT_ANALYTIC,
            },
            rate_divisor: c.rates.divisor,
            rate_phase: c.rates.phase,
            watchdog_timeout_s: 5e-3,
            segment_count: traj.segments().len() as u32,
            segments,
            precision: DDWMR_PRECISION_F64,
            sensors: (&ddwmr_core::sensors::SensorConfig::ideal()).into(),
            initial_pose: DdwmrPose { x: 0.0, y: 0.0, phi: 0.0 },
        }
    }

    /// The controller's precision (`precision`).
    pub(crate) fn scalar(&self) -> Result<Scalar, DdwmrError> {
        match self.precision {
            DDWMR_PRECISION_F64 => Ok(Scalar::F64),
            DDWMR_PRECISION_F32 => Ok(Scalar::F32),
            other => Err(DdwmrError::api(DDWMR_ERR_BAD_ENUM, "precision", f64::from(other))),
        }
    }

    /// The core's configuration, trajectory and watchdog (validated by the constructors that
    /// take them, except the enumerations and the table size, checked here).
    pub(crate) fn core_config(&self) -> Result<(ControllerConfig, Trajectory, Watchdog), DdwmrError> {
        let kind = match self.kind {
            DDWMR_SWITCHED => ControllerKind::Switched,
            DDWMR_AVERAGE => ControllerKind::Average,
            other => return Err(DdwmrError::api(DDWMR_ERR_BAD_ENUM, "kind", f64::from(other))),
        };
        let omega_ref_dot = match self.omega_ref_dot {
            DDWMR_OMEGA_REF_DOT_DIRTY => OmegaRefDot::Dirty,
            DDWMR_OMEGA_REF_DOT_ANALYTIC => OmegaRefDot::Analytic,
            other => return Err(DdwmrError::api(DDWMR_ERR_BAD_ENUM, "omega_ref_dot", f64::from(other))),
        };
        let n = self.segment_count as usize;
        if n > DDWMR_MAX_SEGMENTS {
            return Err(DdwmrError::api(
                DDWMR_ERR_TOO_MANY,
                "trajectory.segments",
                f64::from(self.segment_count),
            ));
        }
        let mut segs = [Segment::default(); DDWMR_MAX_SEGMENTS];
        for (dst, s) in segs.iter_mut().zip(&self.segments) {
            *dst = Segment::new(s.t0, s.t1, s.v0, s.v1, s.w0, s.w1);
        }
        let trajectory =
            Trajectory::new(segs.get(..n).unwrap_or(&[])).map_err(|e| DdwmrError::from_config(&e))?;
        let watchdog =
            Watchdog::from_seconds(self.watchdog_timeout_s).map_err(|e| DdwmrError::from_config(&e))?;
        let cfg = ControllerConfig {
            kind,
            nominal: self.nominal.to_core(),
            switched: SwitchedGains {
                upper: self.switched_upper.to_core(),
                kp: self.switched_kp,
                ki: self.switched_ki,
                hysteresis: self.switched_hysteresis,
            },
            average: AverageGains {
                upper: self.average_upper.to_core(),
                a2: self.average_a2,
                xi2: self.average_xi2,
                wn2: self.average_wn2,
            },
            derivatives: DerivativeConfig { td: self.td, omega_ref_dot },
            rates: RateGroups { divisor: self.rate_divisor, phase: self.rate_phase },
            rate_hz: self.rate_hz,
        };
        Ok((cfg, trajectory, watchdog))
    }
}

/// Reads a caller's config of `T` whose first field is `struct_size`: the bytes it declares
/// over `defaults` (so fields a newer library appended keep their defaults).
///
/// # Safety
/// `src` points to at least 4 readable bytes (the size), and to `struct_size` readable bytes.
pub(crate) unsafe fn read_sized<T: Copy>(src: *const T, defaults: T, v1: usize) -> Result<T, DdwmrError> {
    // SAFETY: the caller's contract: the first field is a u32 at offset 0.
    let declared = unsafe { core::ptr::read_unaligned(src.cast::<u32>()) } as usize;
    if declared < v1 || declared > size_of::<T>() {
        return Err(DdwmrError::api(DDWMR_ERR_STRUCT_SIZE, "struct_size", declared as f64));
    }
    let mut out = defaults;
    // SAFETY: `declared` ≤ size_of::<T>() bytes are readable at `src` (the caller's contract)
    // and writable in `out`; T is a plain repr(C) struct of numbers, valid for any bytes the
    // caller's own T holds.
    unsafe {
        core::ptr::copy_nonoverlapping(src.cast::<u8>(), (&mut out as *mut T).cast::<u8>(), declared);
    }
    Ok(out)
}

/// Smallest `struct_size` of a `DdwmrControllerConfig`.
pub(crate) const fn controller_config_v1() -> usize {
    CONTROLLER_CONFIG_V1
}

/// Fills `cfg` with the paper's configuration for `kind` (`DDWMR_SWITCHED` or `DDWMR_AVERAGE`):
/// 50 kHz, nominal parameters (§3.2), the gains of the paper's experiments, the Table 1
/// trajectory, every level at the base rate, watchdog 5 ms; and sets `struct_size`.
/// A NULL `cfg` is ignored.
///
/// # Safety
/// `cfg` is NULL or valid for writing a `DdwmrControllerConfig`.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_controller_config_default(cfg: *mut DdwmrControllerConfig, kind: u32) {
    // SAFETY: the caller's contract.
    if let Some(out) = unsafe { cfg.as_mut() } {
        *out = DdwmrControllerConfig::paper(kind);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DDWMR_OK;

    /// A struct as a newer library might have it (one field appended) and as an older caller
    /// compiled it.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Newer {
        struct_size: u32,
        a: f64,
        appended: f64,
    }
    #[repr(C)]
    struct Older {
        struct_size: u32,
        a: f64,
    }

    #[test]
    fn an_older_callers_struct_keeps_the_appended_defaults() {
        let v1 = core::mem::offset_of!(Newer, appended);
        let old = Older { struct_size: size_of::<Older>() as u32, a: 2.5 };
        let defaults = Newer { struct_size: 0, a: 0.0, appended: 7.0 };
        // SAFETY: `old` is readable for its declared size.
        let got = unsafe { read_sized((&old as *const Older).cast::<Newer>(), defaults, v1) }.unwrap();
        assert_eq!((got.a, got.appended), (2.5, 7.0));
        // A caller newer than the library, or a size below version 1, is refused.
        for size in [size_of::<Newer>() as u32 + 8, 4] {
            let bad = Newer { struct_size: size, a: 1.0, appended: 1.0 };
            // SAFETY: reads at most size_of::<Newer>() bytes of `bad` (larger sizes are refused first).
            let e = unsafe { read_sized(&bad, defaults, v1) }.unwrap_err();
            assert_eq!((e.status, e.value), (DDWMR_ERR_STRUCT_SIZE, f64::from(size)));
        }
    }

    #[test]
    fn default_config_is_the_paper_s_and_converts_losslessly() {
        let c = DdwmrControllerConfig::paper(DDWMR_AVERAGE);
        assert_eq!(c.struct_size as usize, size_of::<DdwmrControllerConfig>());
        assert!(CONTROLLER_CONFIG_V1 < size_of::<DdwmrControllerConfig>());
        assert!(matches!(c.scalar(), Ok(Scalar::F64)));
        // A version-1 caller's struct ends before `precision`: double precision whatever follows.
        let v1 = DdwmrControllerConfig {
            struct_size: CONTROLLER_CONFIG_V1 as u32,
            precision: DDWMR_PRECISION_F32,
            ..c
        };
        // SAFETY: `v1` is readable for its whole size.
        let read =
            unsafe { read_sized(&v1, DdwmrControllerConfig::paper(0), CONTROLLER_CONFIG_V1) }.ok().unwrap();
        assert!(matches!(read.scalar(), Ok(Scalar::F64)));
        let f32_cfg = DdwmrControllerConfig { precision: DDWMR_PRECISION_F32, ..c };
        assert!(matches!(f32_cfg.scalar(), Ok(Scalar::F32)));
        let bad = DdwmrControllerConfig { precision: 2, ..c };
        let e = bad.scalar().unwrap_err();
        assert_eq!((e.status, e.value), (DDWMR_ERR_BAD_ENUM, 2.0));
        // Version 2 appended the precision, the measurement chain and the start pose after
        // version 1's end.
        assert_eq!(core::mem::offset_of!(DdwmrControllerConfig, precision), CONTROLLER_CONFIG_V1);
        assert!(core::mem::offset_of!(DdwmrControllerConfig, sensors) > CONTROLLER_CONFIG_V1);
        assert_eq!(c.sensors.to_core().unwrap(), ddwmr_core::sensors::SensorConfig::ideal());
        // A version-1 caller's struct keeps the defaults (the ideal chain) for them.
        let mut old = DdwmrControllerConfig::paper(DDWMR_AVERAGE);
        old.struct_size = CONTROLLER_CONFIG_V1 as u32;
        old.sensors.pose = 1;
        // SAFETY: `old` is a whole struct; read_sized reads its first CONTROLLER_CONFIG_V1 bytes.
        let read =
            unsafe { read_sized(&old, DdwmrControllerConfig::paper(0), CONTROLLER_CONFIG_V1) }.unwrap();
        assert_eq!(read.sensors.pose, 0);
        let (cc, traj, wd) = c.core_config().unwrap();
        let mut paper = ControllerConfig { kind: ControllerKind::Average, ..ControllerConfig::default() };
        // b and J are derived again when the controller validates; compare what C sets.
        for m in &mut paper.nominal.motor {
            (m.b, m.j) = (0.0, 0.0);
        }
        assert_eq!(cc, paper);
        assert_eq!(traj, Trajectory::paper());
        assert_eq!(wd.timeout_ns(), 5_000_000);
        assert_eq!(DdwmrError::api(DDWMR_OK, "x", 0.0).param[..2], [b'x' as core::ffi::c_char, 0]);
    }

    #[test]
    fn error_names_are_truncated_and_terminated() {
        let long = "p".repeat(100);
        let e = DdwmrError::api(DDWMR_ERR_BAD_ENUM, &long, 1.0);
        assert_eq!(e.param[DDWMR_PARAM_LEN_TEST - 1], 0);
        assert!(e.param[..DDWMR_PARAM_LEN_TEST - 1].iter().all(|&c| c == b'p' as core::ffi::c_char));
    }
    const DDWMR_PARAM_LEN_TEST: usize = crate::DDWMR_PARAM_LEN;
}
