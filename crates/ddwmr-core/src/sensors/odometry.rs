//! Odometry: the pose integrated from measured wheel-angle increments with the plant's own
//! exact-arc update (docs/model.md §3.4): Δs = r(Δθ_r + Δθ_l)/2, Δφ = r(Δθ_r − Δθ_l)/(2l).
//!
//! With exact increments (no encoder) it repeats the plant's arithmetic and so equals the true
//! pose bit for bit; with encoder counts the increments sum to the quantised angles, so its
//! error stays at the scale of a count (no slip is modelled). It uses the geometry the robot's
//! software believes in (the controller's nominal r and l).

use crate::params::Robot;
use crate::pose::{Pose, TrackedPose, Trig};
use crate::wheels::PerWheel;

/// The odometry pose and the constants of eq. 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Odometry {
    pose: TrackedPose,
    half_r: f64,
    r_over_2l: f64,
}

impl Odometry {
    /// Starting at `start` (the robot's known initial pose) with the geometry of `robot`.
    pub fn new(robot: &Robot, start: Pose) -> Self {
        Self { pose: TrackedPose::new(start), half_r: 0.5 * robot.r, r_over_2l: robot.r / (2.0 * robot.l) }
    }

    /// Back to `start`.
    pub fn reset(&mut self, start: Pose) {
        self.pose = TrackedPose::new(start);
    }

    /// Advances by the wheel-angle increments `d` (rad, [right, left]).
    #[inline]
    pub fn advance(&mut self, d: PerWheel) {
        let [dr, dl] = d.0;
        self.pose.advance_arc(self.half_r * (dr + dl), self.r_over_2l * (dr - dl));
    }

    /// The pose and the sin and cos of its heading.
    #[inline]
    pub fn get(&self) -> (Pose, Trig) {
        (self.pose.pose, self.pose.trig)
    }
}
