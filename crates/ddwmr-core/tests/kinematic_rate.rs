//! The high level's convergence rate in the closed loop, from the linearised error dynamics.
//!
//! On the straight start of the paper's trajectory (φ* = 0, ω_ref = 0) with the robot a distance
//! d0 behind its reference and no heading or lateral error, eq. 8–9 ask for the body speed
//! v = r(ω_r* + ω_l*)/2 = v_ref·cos e3 + K1·e1 with e1 = K2·Δx (eq. 4). If the lower levels track,
//! dΔx/dt = v_ref − v = −K1·K2·Δx: the along-track error decays as d0·exp(−K1·K2·t), 30 /s with
//! the average hierarchy's K1 = 15, K2 = 2 (§3.2 item 6). Its lower levels are not ideal (the
//! speed loop lags, then overshoots a little), so the check allows twice the linear prediction at
//! t = 0.1 s: 2·e⁻³·d0 = 1.0 mm for d0 = 1 cm (measured: 0.30 mm). With K1 = 10
//! the prediction alone is 1.35 mm (measured: 1.37 mm), with K1 = 5 it is 3.7 mm (measured: 3.8 mm), so a wrong K1,
//! K2 or e1 term fails here in closed loop, independently of the pinned defaults.

use ddwmr_core::{ControllerKind, Pose, Scenario, SimConfig, Simulation};

#[test]
fn along_track_offset_decays_at_k1_k2_on_the_average_hierarchy() {
    let d0 = 0.01;
    let mut cfg = SimConfig::paper(ControllerKind::Average, 50_000.0);
    cfg.initial_pose = Pose::new(-d0, 0.0, 0.0);
    let (k1, k2) = (15.0, 2.0);
    let mut sim = Simulation::new(cfg, &Scenario::nominal()).unwrap();
    let mut at = |t: f64| {
        let mut last = None;
        while sim.tick() < sim.ticks_for(t) {
            let r = sim.step();
            // The reference stays on the x axis until 2 s: only the along-track error is excited.
            assert!((r.pose_ref.y - r.pose.y).abs() < 1e-5, "lateral error at t = {}: {r:?}", r.t);
            last = Some(r);
        }
        let r = last.unwrap();
        r.pose_ref.x - r.pose.x
    };
    let early = at(0.02);
    // Still behind (no jump, no sign change) and already moving in: the law acts from tick 0.
    assert!(early > 0.5 * d0 && early < d0, "Δx(0.02 s) = {early}");
    let t = 0.1;
    let late = at(t);
    let bound = 2.0 * d0 * (-k1 * k2 * t).exp();
    assert!(late.abs() < bound, "Δx({t} s) = {late} m, bound {bound} m (2× the linear prediction)");
}
