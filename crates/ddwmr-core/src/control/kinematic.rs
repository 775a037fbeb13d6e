//! High level: kinematic tracking control of the robot (eq. 4, 5, 8, 9).
//!
//! Written over the controller's scalar `R` ([`Real`]: `f64`, or `f32` for the
//! single-precision controller); the gains and the geometry are designed in `f64` and rounded
//! to `R` once ([`KinematicGains::cast`], [`Geometry::cast`]).

use crate::params::{Robot, UpperGains};
use crate::pose::{Pose, Trig};
use crate::real::Real;
use crate::trajectory::RefSample;

/// Tracking errors of eq. 4, with α = 1/K3:
/// e1 = K2(cos φ·Δx + sin φ·Δy), e2 = K2(−sin φ·Δx + cos φ·Δy) + α·Δφ, e3 = Δφ,
/// where Δ = reference − robot and φ is the robot's heading (e1, e2 in K2·m units; e3 rad).
#[inline]
pub fn errors<R: Real>(pose: &Pose<R>, reference: &Pose<R>, k2: R, alpha: R) -> [R; 3] {
    errors_with(pose, reference, k2, alpha, Trig::of(pose.phi))
}

/// [`errors`] with sin φ, cos φ already known.
#[inline]
pub fn errors_with<R: Real>(pose: &Pose<R>, reference: &Pose<R>, k2: R, alpha: R, trig: Trig<R>) -> [R; 3] {
    let (s, c) = (trig.sin, trig.cos);
    let dx = reference.x - pose.x;
    let dy = reference.y - pose.y;
    let dphi = reference.phi - pose.phi;
    [k2 * (c * dx + s * dy), k2 * (c * dy - s * dx) + alpha * dphi, dphi]
}

/// The high level's gains: K1 (1/s) and K3 (1/s) of eq. 6–7, K2 (1/m) of eq. 4, and
/// α = 1/K3 (the condition of the paper's ref. \[63\]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicGains<R = f64> {
    /// K1, 1/s.
    pub k1: R,
    /// K2, 1/m.
    pub k2: R,
    /// K3, 1/s.
    pub k3: R,
    /// α = 1/K3, s.
    pub alpha: R,
}

impl KinematicGains {
    /// From K1, K2, K3, with α = 1/K3.
    pub fn new(k1: f64, k2: f64, k3: f64) -> Self {
        Self { k1, k2, k3, alpha: 1.0 / k3 }
    }

    /// The high-level part of a hierarchy's gains.
    pub fn of(g: &UpperGains) -> Self {
        Self { k1: g.k1, k2: g.k2, k3: g.k3, alpha: g.alpha() }
    }
}

impl<R: Real> KinematicGains<R> {
    /// Each gain rounded to precision `S`.
    pub fn cast<S: Real>(&self) -> KinematicGains<S> {
        let c = |v: R| S::from_f64(v.to_f64());
        KinematicGains { k1: c(self.k1), k2: c(self.k2), k3: c(self.k3), alpha: c(self.alpha) }
    }
}

/// The robot geometry as eq. 8–9 use it: half track l (m) and 1/r (1/m), so the laws divide
/// by nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry<R = f64> {
    /// Half the distance between the wheels l, m.
    pub l: R,
    /// 1/r, the inverse wheel radius, 1/m.
    pub inv_r: R,
}

impl Geometry {
    /// From the robot's r and l.
    pub fn of(robot: &Robot) -> Self {
        Self::of_wheelbase(Wheelbase::of(robot))
    }
}

impl<R: Real> Geometry<R> {
    /// From r and l in the controller's precision (1/r computed in it).
    #[inline(always)]
    pub fn of_wheelbase(w: Wheelbase<R>) -> Self {
        Self { l: w.l, inv_r: R::ONE / w.r }
    }

    /// Both rounded to precision `S`.
    pub fn cast<S: Real>(&self) -> Geometry<S> {
        Geometry { l: S::from_f64(self.l.to_f64()), inv_r: S::from_f64(self.inv_r.to_f64()) }
    }
}

/// The robot's wheel radius r (m) and half track l (m) in the controller's precision: what
/// eq. 2 uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheelbase<R = f64> {
    /// Wheel radius r, m.
    pub r: R,
    /// Half the distance between the wheels l, m.
    pub l: R,
}

impl Wheelbase {
    /// The robot's r and l.
    pub fn of(robot: &Robot) -> Self {
        Self { r: robot.r, l: robot.l }
    }
}

impl<R: Real> Wheelbase<R> {
    /// Both rounded to precision `S`.
    pub fn cast<S: Real>(&self) -> Wheelbase<S> {
        Wheelbase { r: S::from_f64(self.r.to_f64()), l: S::from_f64(self.l.to_f64()) }
    }
}

/// The robot's body velocities: v (m/s) along its heading and ω (rad/s) counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyVelocity<R = f64> {
    /// Linear velocity v, m/s.
    pub v: R,
    /// Angular velocity ω, rad/s.
    pub w: R,
}

/// Wheel speed references ω_r*, ω_l* (rad/s) of eq. 8–9 from the errors and the reference's
/// v_ref (m/s), ω_ref (rad/s) (its rates are not used).
#[inline]
pub fn wheel_speed_refs(e: [f64; 3], refs: RefSample, gains: KinematicGains, robot: &Robot) -> [f64; 2] {
    wheel_speed_refs_with(e, Trig::of(e[2]), refs, gains, Geometry::of(robot))
}

/// [`wheel_speed_refs`] with sin e3, cos e3 already known, in any precision.
#[inline]
pub fn wheel_speed_refs_with<R: Real>(
    e: [R; 3],
    e3: Trig<R>,
    refs: RefSample<R>,
    gains: KinematicGains<R>,
    geometry: Geometry<R>,
) -> [R; 2] {
    let (s3, c3) = (e3.sin, e3.cos);
    let (l, inv_r) = (geometry.l, geometry.inv_r);
    let common = refs.v * c3 + gains.k1 * e[0];
    let turn = refs.v * l * gains.k2 * e[1] + l * (refs.w + gains.k3 * s3);
    [(common + turn) * inv_r, (common - turn) * inv_r]
}

/// Error rates of eq. 5 for the robot's body velocities:
/// ė1 = −K2·v + (e2 − α·e3)·ω + K2·v_ref·cos e3, ė2 = −(e1 + α)·ω + K2·v_ref·sin e3 + α·ω_ref,
/// ė3 = ω_ref − ω.
#[inline]
pub fn error_rates(e: [f64; 3], body: BodyVelocity, refs: RefSample, gains: KinematicGains) -> [f64; 3] {
    error_rates_with(e, Trig::of(e[2]), body, refs, gains)
}

/// [`error_rates`] with sin e3, cos e3 already known, in any precision.
#[inline]
pub fn error_rates_with<R: Real>(
    e: [R; 3],
    e3: Trig<R>,
    body: BodyVelocity<R>,
    refs: RefSample<R>,
    gains: KinematicGains<R>,
) -> [R; 3] {
    let (s3, c3) = (e3.sin, e3.cos);
    let (k2, alpha) = (gains.k2, gains.alpha);
    let (v, w) = (body.v, body.w);
    [
        -k2 * v + (e[1] - alpha * e[2]) * w + k2 * refs.v * c3,
        -(e[0] + alpha) * w + k2 * refs.v * s3 + alpha * refs.w,
        refs.w - w,
    ]
}

/// Time derivative of eq. 8–9 along the error dynamics (the analytic ω̇* option), rad/s², from
/// the errors, their rates `e_dot` (eq. 5) and the reference's v_ref, v̇_ref, ω̇_ref.
#[inline]
pub fn wheel_speed_ref_rates(
    e: [f64; 3],
    e_dot: [f64; 3],
    refs: RefSample,
    gains: KinematicGains,
    robot: &Robot,
) -> [f64; 2] {
    wheel_speed_ref_rates_with(e, Trig::of(e[2]), e_dot, refs, gains, Geometry::of(robot))
}

/// [`wheel_speed_ref_rates`] with sin e3, cos e3 already known, in any precision.
#[inline]
pub fn wheel_speed_ref_rates_with<R: Real>(
    e: [R; 3],
    e3: Trig<R>,
    e_dot: [R; 3],
    refs: RefSample<R>,
    gains: KinematicGains<R>,
    geometry: Geometry<R>,
) -> [R; 2] {
    let (s3, c3) = (e3.sin, e3.cos);
    let (k1, k2, k3) = (gains.k1, gains.k2, gains.k3);
    let (v_ref, v_ref_dot, w_ref_dot) = (refs.v, refs.v_dot, refs.w_dot);
    let l = geometry.l;
    let common = v_ref_dot * c3 - v_ref * s3 * e_dot[2] + k1 * e_dot[0];
    let turn = l * k2 * (v_ref_dot * e[1] + v_ref * e_dot[1]) + l * (w_ref_dot + k3 * c3 * e_dot[2]);
    [(common + turn) * geometry.inv_r, (common - turn) * geometry.inv_r]
}

/// Robot velocities from wheel speeds (eq. 2): v = r(ω_r + ω_l)/2, ω = r(ω_r − ω_l)/(2l).
#[inline]
pub fn body_velocity(omega: [f64; 2], robot: &Robot) -> BodyVelocity {
    body_velocity_of(omega, Wheelbase::of(robot))
}

/// [`body_velocity`] in any precision.
#[inline]
pub fn body_velocity_of<R: Real>(omega: [R; 2], w: Wheelbase<R>) -> BodyVelocity<R> {
    BodyVelocity {
        v: R::from_f64(0.5) * w.r * (omega[0] + omega[1]),
        w: w.r * (omega[0] - omega[1]) / (R::from_f64(2.0) * w.l),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: Robot = Robot { r: 0.075, l: 0.19 };

    fn gains() -> KinematicGains {
        KinematicGains::new(3.0, 2.0, 3.0)
    }

    fn refs(v: f64, w: f64, v_dot: f64, w_dot: f64) -> RefSample {
        RefSample { v, w, v_dot, w_dot }
    }

    #[test]
    fn errors_hand_values() {
        // φ = π/6, Δ = (0.1, −0.2, 0.05), K2 = 2, α = 1/3.
        let pose = Pose::new(1.0, 2.0, core::f64::consts::FRAC_PI_6);
        let reference = Pose::new(1.1, 1.8, core::f64::consts::FRAC_PI_6 + 0.05);
        let e = errors(&pose, &reference, 2.0, 1.0 / 3.0);
        let (c, s) = (3f64.sqrt() / 2.0, 0.5);
        let e1 = 2.0 * (c * 0.1 + s * -0.2); // −0.0267949…
        let e2 = 2.0 * (-s * 0.1 + c * -0.2) + 0.05 / 3.0;
        assert!((e[0] - e1).abs() < 1e-14 && (e[0] - -0.026_794_919_243_112_3).abs() < 1e-12);
        assert!((e[1] - e2).abs() < 1e-14 && (e[1] - -0.429_743_494_847_108_8).abs() < 1e-12);
        assert!((e[2] - 0.05).abs() < 1e-15);
    }

    #[test]
    fn wheel_refs_hand_values() {
        // Zero error: ω* = (v_ref ± l·ω_ref)/r.
        let w = wheel_speed_refs([0.0; 3], refs(0.3, 0.9, 0.0, 0.0), gains(), &ROBOT);
        assert!((w[0] - (0.3 + 0.19 * 0.9) / 0.075).abs() < 1e-13);
        assert!((w[1] - (0.3 - 0.19 * 0.9) / 0.075).abs() < 1e-13);
        // e = (0.1, 0.2, 0.3), v_ref 0.5, ω_ref −0.4, K = (3, 2, 3):
        // common = 0.5·cos0.3 + 0.3 = 0.777668, turn = 0.5·0.19·2·0.2 + 0.19(−0.4 + 3 sin 0.3)
        let w = wheel_speed_refs([0.1, 0.2, 0.3], refs(0.5, -0.4, 0.0, 0.0), gains(), &ROBOT);
        let common = 0.5 * 0.3f64.cos() + 0.3;
        let turn = 0.038 + 0.19 * (-0.4 + 3.0 * 0.3f64.sin());
        assert!((w[0] - (common + turn) / 0.075).abs() < 1e-12);
        assert!((w[1] - (common - turn) / 0.075).abs() < 1e-12);
        assert!((w[0] - 12.108_196_831_463_55).abs() < 1e-11, "{}", w[0]);
        assert!((w[1] - 8.629_623_023_544_525).abs() < 1e-11, "{}", w[1]);
    }

    #[test]
    fn error_rates_match_finite_difference_of_errors() {
        // Move robot and reference by their kinematics over a tiny step and compare.
        let (v, w, vr, wr) = (0.4, 0.3, 0.5, -0.2);
        let (k2, alpha) = (2.0, 1.0 / 3.0);
        let p = Pose::new(0.1, -0.05, 0.4);
        let r = Pose::new(0.15, 0.02, 0.55);
        let e = errors(&p, &r, k2, alpha);
        let g = KinematicGains { k1: 3.0, k2, k3: 3.0, alpha };
        let rates = error_rates(e, BodyVelocity { v, w }, refs(vr, wr, 0.0, 0.0), g);
        let h = 1e-7;
        let adv = |q: Pose, v: f64, w: f64, h: f64| {
            Pose::new(q.x + h * v * q.phi.cos(), q.y + h * v * q.phi.sin(), q.phi + h * w)
        };
        let ep = errors(&adv(p, v, w, h), &adv(r, vr, wr, h), k2, alpha);
        let em = errors(&adv(p, v, w, -h), &adv(r, vr, wr, -h), k2, alpha);
        for i in 0..3 {
            let fd = (ep[i] - em[i]) / (2.0 * h);
            assert!((fd - rates[i]).abs() < 1e-7, "{i}: {fd} vs {}", rates[i]);
        }
    }

    #[test]
    fn ref_rates_match_finite_difference() {
        let e = [0.1, -0.2, 0.3];
        let ed = [0.5, 0.7, -0.4];
        let (vr, vrd, wr, wrd) = (0.3, 0.2, 0.9, -0.5);
        let h = 1e-6;
        let at = |s: f64| {
            let es = [e[0] + s * ed[0], e[1] + s * ed[1], e[2] + s * ed[2]];
            wheel_speed_refs(es, refs(vr + s * vrd, wr + s * wrd, 0.0, 0.0), gains(), &ROBOT)
        };
        let rates = wheel_speed_ref_rates(e, ed, refs(vr, wr, vrd, wrd), gains(), &ROBOT);
        let (p, m) = (at(h), at(-h));
        for j in 0..2 {
            let fd = (p[j] - m[j]) / (2.0 * h);
            assert!((fd - rates[j]).abs() < 1e-6, "{j}: {fd} vs {}", rates[j]);
        }
    }

    #[test]
    fn body_velocity_inverts_wheel_refs() {
        let w = wheel_speed_refs([0.0; 3], refs(0.3, 0.9, 0.0, 0.0), gains(), &ROBOT);
        let b = body_velocity(w, &ROBOT);
        assert!((b.v - 0.3).abs() < 1e-14 && (b.w - 0.9).abs() < 1e-14);
    }
}
