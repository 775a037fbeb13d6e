//! The core's record-stream fingerprint for C, to compare a C-driven loop with the Rust
//! simulation bit for bit.

use ddwmr_core::{Pose, Record, RecordHash};

/// Every signal of one closed-loop tick, as the Rust `Record` (fields in the same order).
/// Index 0 = right, 1 = left.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrRecord {
    /// Tick k.
    pub tick: u64,
    /// t_k, s.
    pub t: f64,
    /// Robot pose (x, y, φ) at t_k.
    pub pose: crate::DdwmrPose,
    /// Reference pose at t_k.
    pub pose_ref: crate::DdwmrPose,
    /// Tracking errors e1, e2, e3.
    pub e: [f64; 3],
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
    /// Wheel speed references ω_j*, rad/s.
    pub omega_ref: [f64; 2],
    /// Converter output voltages v_j, V.
    pub v: [f64; 2],
    /// Voltage references ϑ_j, V.
    pub v_ref: [f64; 2],
    /// Inductor currents i_j, A.
    pub i: [f64; 2],
    /// Armature currents i_a,j, A.
    pub ia: [f64; 2],
    /// Switched: i*_j (A); average: u_av,j.
    pub low: [f64; 2],
    /// Switch states u_k.
    pub u: [f64; 2],
    /// `DDWMR_SAT_*` bits (only the low 8 bits count).
    pub saturation: u32,
    /// Nonzero if the safe state is latched.
    pub fault: u32,
}

/// A running fingerprint (FNV-1a over 64-bit words of every record field).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrHash {
    /// The fingerprint so far (also the value `ddwmr_hash_finish` returns).
    pub state: u64,
}

impl From<&DdwmrRecord> for Record {
    fn from(r: &DdwmrRecord) -> Self {
        let pose = |p: crate::DdwmrPose| Pose::new(p.x, p.y, p.phi);
        Record {
            tick: r.tick,
            t: r.t,
            pose: pose(r.pose),
            pose_ref: pose(r.pose_ref),
            e: r.e,
            omega: r.omega,
            omega_ref: r.omega_ref,
            v: r.v,
            v_ref: r.v_ref,
            i: r.i,
            ia: r.ia,
            low: r.low,
            u: r.u,
            saturation: (r.saturation & 0xFF) as u8,
            fault: r.fault != 0,
            measured: None,
        }
    }
}

/// Starts a fingerprint of an empty stream. A NULL `h` is ignored.
///
/// # Safety
/// `h` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_hash_init(h: *mut DdwmrHash) {
    // SAFETY: the caller's contract.
    if let Some(h) = unsafe { h.as_mut() } {
        h.state = RecordHash::new().finish();
    }
}

/// Mixes every field of `r` into `h` (the function the Rust side, the Python wheel and the
/// firmware use). NULL pointers are ignored.
///
/// # Safety
/// `h` is NULL or valid for reads and writes; `r` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_hash_push(h: *mut DdwmrHash, r: *const DdwmrRecord) {
    // SAFETY: the caller's contract.
    if let (Some(h), Some(r)) = unsafe { (h.as_mut(), r.as_ref()) } {
        let mut f = RecordHash::resume(h.state);
        f.push(&Record::from(r));
        h.state = f.finish();
    }
}

/// The fingerprint so far (0 for a NULL `h`).
///
/// # Safety
/// `h` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_hash_finish(h: *const DdwmrHash) -> u64 {
    // SAFETY: the caller's contract.
    unsafe { h.as_ref() }.map_or(0, |h| h.state)
}

/// Mixes what the controller saw (`ddwmr_controller_measurement`: pose, ω, v, i) into `h`:
/// pushed right after a tick's record, it gives the Rust `Simulation`'s hash of a run with a
/// measurement chain (whose records carry it).
///
/// # Safety
/// `h` is NULL or an initialised hash; `m` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_hash_push_measured(h: *mut DdwmrHash, m: *const crate::DdwmrMeasurement) {
    // SAFETY: the caller's contract.
    if let (Some(h), Some(m)) = (unsafe { h.as_mut() }, unsafe { m.as_ref() }) {
        let mut rh = ddwmr_core::RecordHash::resume(h.state);
        rh.push_measured(&m.to_core());
        h.state = rh.finish();
    }
}
