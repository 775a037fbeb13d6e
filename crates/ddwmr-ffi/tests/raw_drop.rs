//! `ddwmr_controller_step_raw` on a dropped sample: the decoder does not advance, so the next
//! sample carries both ticks' increments (what the header documents). An encoder on each wheel,
//! speed from count differences, pose from odometry.

// Calls the C API as C does (the library allows unsafe code for the same reason).
#![allow(unsafe_code)]

use core::mem::MaybeUninit;

use ddwmr_ffi::*;

fn controller() -> Box<DdwmrController> {
    let mut cfg = MaybeUninit::<DdwmrControllerConfig>::uninit();
    // SAFETY: valid storage for a config, written in full by the call.
    let mut cfg = unsafe {
        ddwmr_controller_config_default(cfg.as_mut_ptr(), DDWMR_SWITCHED);
        cfg.assume_init()
    };
    // SAFETY: valid storage for a sensor config.
    assert_eq!(unsafe { ddwmr_sensor_config_ideal(&mut cfg.sensors) }, DDWMR_OK);
    cfg.sensors.counts_per_rev = 1_000;
    cfg.sensors.mount = DDWMR_MOUNT_WHEEL;
    cfg.sensors.speed = DDWMR_SPEED_ENCODER;
    cfg.sensors.pose = DDWMR_POSE_ODOMETRY;
    // Zeroed storage is not an initialised controller (no magic word); init writes one.
    // SAFETY: DdwmrController is plain bytes.
    let mut c: Box<DdwmrController> = Box::new(unsafe { core::mem::zeroed() });
    // SAFETY: valid storage and config; no error report wanted.
    assert_eq!(unsafe { ddwmr_controller_init(&mut *c, &cfg, core::ptr::null_mut()) }, DDWMR_OK);
    let rest = sample(true, [0, 0]);
    // SAFETY: an initialised controller and a valid sample.
    assert_eq!(unsafe { ddwmr_controller_prime_raw(&mut *c, &rest) }, DDWMR_OK);
    c
}

fn sample(valid: bool, counts: [i32; 2]) -> DdwmrRawSample {
    // SAFETY: DdwmrRawSample is plain numbers; zero is a valid value of each.
    let mut s: DdwmrRawSample = unsafe { core::mem::zeroed() };
    s.valid = u32::from(valid);
    s.counts = counts;
    s.v = [5.0, 5.0];
    s.i = [0.1, 0.1];
    s
}

/// Runs the samples; returns the measurement the controller last ran on and each tick's
/// outcome.
fn run(samples: &[DdwmrRawSample]) -> (DdwmrMeasurement, Vec<u32>) {
    let mut c = controller();
    let mut outcomes = Vec::new();
    for s in samples {
        let mut out = MaybeUninit::<DdwmrOutput>::uninit();
        // SAFETY: an initialised controller, a valid sample, storage for the output.
        assert_eq!(unsafe { ddwmr_controller_step_raw(&mut *c, s, out.as_mut_ptr()) }, DDWMR_OK);
        // SAFETY: written by the call (status OK).
        outcomes.push(unsafe { out.assume_init() }.outcome);
    }
    let mut m = MaybeUninit::<DdwmrMeasurement>::uninit();
    // SAFETY: as above.
    assert_eq!(unsafe { ddwmr_controller_measurement(&mut *c, m.as_mut_ptr()) }, DDWMR_OK);
    // SAFETY: written by the call (status OK).
    (unsafe { m.assume_init() }, outcomes)
}

#[test]
fn a_dropped_sample_leaves_both_increments_to_the_next() {
    let (c1, c2) = ([4, 3], [8, 6]);
    let (all, ran) = run(&[sample(true, c1), sample(true, c2)]);
    let (dropped, held) = run(&[sample(false, c1), sample(true, c2)]);
    let (direct, _) = run(&[sample(true, c2)]);
    assert_eq!(
        (ran.as_slice(), held.as_slice()),
        ([DDWMR_RAN; 2].as_slice(), [DDWMR_HELD, DDWMR_RAN].as_slice())
    );
    // The decoder skipped the dropped tick: after it, the sample decodes as if it were the
    // first after the rest reading, one tick's worth of speed from two ticks' counts.
    let fields =
        |m: &DdwmrMeasurement| [m.x, m.y, m.phi, m.omega[0], m.omega[1], m.v[0], m.v[1], m.i[0], m.i[1]];
    assert_eq!(fields(&dropped), fields(&direct));
    // rad per count over one tick of 20 µs (the default rate, 50 kHz).
    let k = core::f64::consts::TAU / 1_000.0 * 50_000.0;
    for j in 0..2 {
        let one_tick = f64::from(c2[j] - c1[j]) * k;
        let both = f64::from(c2[j]) * k;
        assert!(
            (all.omega[j] - one_tick).abs() <= 1e-9 * one_tick,
            "wheel {j}: {} against {one_tick}",
            all.omega[j]
        );
        assert!(
            (dropped.omega[j] - both).abs() <= 1e-9 * both,
            "wheel {j}: {} against {both}",
            dropped.omega[j]
        );
    }
    // The pose moved the same counts either way (the two arcs and the one differ only in how
    // the turn is split).
    assert!((all.x - dropped.x).abs() < 1e-9 && (all.phi - dropped.phi).abs() < 1e-9);
    assert!(all.x > 0.0, "the robot moved forward: {}", all.x);
}
