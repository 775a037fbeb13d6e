//! Every default parameter and gain is the paper's (§2.2, §3.2, eq. 15–17, 25, the β of eq.
//! 43–44), written out here by hand so that a changed default fails a test instead of moving
//! the results quietly. The motor's armature values (k_e = k_m = 1.2 V·s/rad, R_a = 1.5 Ω,
//! L_a = 2 mH) are the project's stated assumption (the paper gives only τ and K); b and J follow
//! from eq. 14, computed here by hand to 12 digits.

use ddwmr_core::{
    AverageGains, Buck, ControllerConfig, ControllerKind, DerivativeConfig, Motor, OmegaRefDot, Params,
    PlantModel, SimConfig, SwitchedGains,
};

/// |a − b| ≤ 1e-12·|b| (hand values are written to 12+ significant digits).
fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * b.abs(), "{what}: {a} != {b}");
}

#[test]
fn robot_geometry_is_the_papers() {
    let p = Params::default();
    assert_eq!((p.robot.r, p.robot.l), (0.075, 0.19)); // §3.2: r = 0.075 m, l = 0.19 m
}

#[test]
fn motors_are_the_papers_first_order_fits() {
    let p = Params::default();
    for (m, k, phi, b, j, side) in [
        // eq. 15 and 17: τ_r = 20 ms, K_r = 0.634, φ_r = 31.7; b = (1.2/0.634 − 1.44)/1.5,
        // J = 0.02·(1.2/0.634)/1.5
        (p.motor[0], 0.634, 31.7, 0.301_829_652_997, 0.025_236_593_059_9, "right"),
        // eq. 16 and 17: τ_l = 20 ms, K_l = 0.580, φ_l = 29; b = (1.2/0.58 − 1.44)/1.5,
        // J = 0.02·(1.2/0.58)/1.5
        (p.motor[1], 0.580, 29.0, 0.419_310_344_828, 0.027_586_206_896_6, "left"),
    ] {
        assert_eq!((m.tau, m.k), (0.02, k), "{side}");
        assert_eq!((m.ke, m.km, m.ra, m.la), (1.2, 1.2, 1.5, 2e-3), "{side}");
        close(m.zeta(), 50.0, "zeta"); // eq. 13, 17: ζ = 1/τ = 50 /s
        close(m.phi(), phi, "phi");
        assert!((m.b - b).abs() < 1e-12, "{side} b = {}", m.b);
        assert!((m.j - j).abs() < 1e-13, "{side} J = {}", m.j);
    }
    assert_eq!(Motor::paper_right(), p.motor[0]);
    assert_eq!(Motor::paper_left(), p.motor[1]);
}

#[test]
fn bucks_are_the_papers() {
    let p = Params::default();
    // §3.2: C = 220 µF, R = 100 Ω (both); L_r = 10.129 mH, L_l = 10.6 mH; E = 28 V.
    let right = Buck { l: 10.129e-3, c: 220e-6, r: 100.0, e: 28.0 };
    let left = Buck { l: 10.6e-3, c: 220e-6, r: 100.0, e: 28.0 };
    assert_eq!(p.buck, [right, left]);
}

#[test]
fn switched_gains_are_the_papers() {
    let g = SwitchedGains::default();
    // §3.2 (5): K1 = 3, K2 = 2, K3 = 3; ζ1 = 0.4, ωn1 = 10; Kp = 45, Ki = 100; no hysteresis.
    let u = g.upper;
    assert_eq!((u.k1, u.k2, u.k3, u.zeta1, u.wn1), (3.0, 2.0, 3.0, 0.4, 10.0));
    assert_eq!((g.kp, g.ki, g.hysteresis), (45.0, 100.0, 0.0));
    let (kp, ki) = u.kp_ki(); // eq. 25: kp = 2ζ1ωn1 = 8, ki = ωn1² = 100
    close(kp, 8.0, "kp");
    close(ki, 100.0, "ki");
    close(u.alpha(), 1.0 / 3.0, "alpha"); // α = 1/K3
}

#[test]
fn average_gains_are_the_papers() {
    let g = AverageGains::default();
    // §3.2 (6): K1 = 15, K2 = 2, K3 = 20; ζ1 = 3, ωn1 = 20; a2 = 180, ξ2 = 150, ωn2 = 400.
    let u = g.upper;
    assert_eq!((u.k1, u.k2, u.k3, u.zeta1, u.wn1), (15.0, 2.0, 20.0, 3.0, 20.0));
    assert_eq!((g.a2, g.xi2, g.wn2), (180.0, 150.0, 400.0));
    let (kp, ki) = u.kp_ki(); // eq. 25: kp = 2·3·20 = 120, ki = 20² = 400
    close(kp, 120.0, "kp");
    close(ki, 400.0, "ki");
    close(u.alpha(), 0.05, "alpha");
    // β2 = a2 + 2ξ2ωn2 = 180 + 120 000; β1 = 2ξ2ωn2·a2 + ωn2² = 21 600 000 + 160 000;
    // β0 = a2·ωn2² = 180·160 000.
    let (b2, b1, b0) = g.betas();
    close(b2, 120_180.0, "beta2");
    close(b1, 21_760_000.0, "beta1");
    close(b0, 28_800_000.0, "beta0");
}

#[test]
fn controllers_and_simulations_start_from_these_defaults() {
    let c = ControllerConfig::default();
    assert_eq!(c.nominal, Params::default());
    assert_eq!(c.switched, SwitchedGains::default());
    assert_eq!(c.average, AverageGains::default());
    assert_eq!(c.rate_hz, 50_000.0);
    // The derivative convention: dirty derivatives with T_d = 1 ms.
    assert_eq!(c.derivatives, DerivativeConfig { td: 1e-3, omega_ref_dot: OmegaRefDot::Dirty });
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let s = SimConfig::paper(kind, 50_000.0);
        assert_eq!(s.controller.kind, kind);
        assert_eq!((s.controller.nominal, s.truth), (Params::default(), Params::default()));
        assert_eq!((s.controller.switched, s.controller.average), (c.switched, c.average));
        assert_eq!(s.plant, PlantModel::Coupled);
    }
}

#[test]
fn the_trajectory_is_table_1() {
    use ddwmr_core::trajectory::Trajectory;
    // Table 1: (t_i, t_f, v_i, v_f, ω_i, ω_f) of each segment, s, m/s and rad/s.
    let table = [
        (0.0, 1.0, 0.0, 0.5, 0.0, 0.0),
        (1.0, 2.0, 0.5, 0.5, 0.0, 0.0),
        (2.0, 3.0, 0.5, 0.3, 0.0, 0.9),
        (3.0, 6.5, 0.3, 0.3, 0.9, 0.9),
        (6.5, 9.0, 0.3, 0.3, 0.9, -0.9),
        (9.0, 12.5, 0.3, 0.3, -0.9, -0.9),
        (12.5, 15.8, 0.3, 0.3, -0.9, 0.0),
        (15.8, 16.8, 0.3, 0.0, 0.0, 0.0),
    ];
    let segs: Vec<_> =
        Trajectory::paper().segments().iter().map(|s| (s.t0, s.t1, s.v0, s.v1, s.w0, s.w1)).collect();
    assert_eq!(segs, table);
}
