//! Each wheel of the plant (drive train and converter) depends on its own parameters only, for
//! the ideal and the diode power stage, at the nominal load and at a reserved one (found by
//! mutation testing, docs/mutants.md: a wheel index taken from the other wheel, in any of the
//! tables the plant builds, passed every test, since the paper's two wheels are alike).

use ddwmr_core::plant::{Plant, PowerStage};
use ddwmr_core::{Params, PlantModel, Pose};

fn wheel_states(stage: PowerStage, params: Params, r_scale: f64, e_scale: f64) -> Vec<[[f64; 5]; 2]> {
    let mut p =
        Plant::with_power_stage(PlantModel::Coupled, params, stage, 50_000.0, Pose::default()).unwrap();
    p.reserve_load_scale(r_scale);
    p.validate_reserved().unwrap();
    (0..4_000u32)
        .map(|k| {
            if k == 400 {
                p.set_scales([r_scale; 2], [e_scale; 2]);
            }
            // A different duty on each wheel.
            p.step([f64::from(u8::from(k % 5 < 3)), f64::from(u8::from(k % 7 < 2))]);
            let (s, d) = (p.state(), p.wheel_increments());
            [0, 1].map(|j| [s.i[j], s.v[j], s.ia[j], s.omega[j], d[j]])
        })
        .collect()
}

#[test]
fn each_wheel_follows_its_own_parameters_only() {
    let paper = Params::default();
    let right = paper.buck[0];
    let [motor_r, motor_l] = paper.motor;
    // Two converters and motors that differ in every value.
    let other_buck =
        ddwmr_core::Buck { l: right.l * 1.7, c: right.c * 0.6, r: right.r * 0.8, e: right.e * 0.9 };
    let m = motor_r;
    let other_motor =
        ddwmr_core::Motor::new(m.tau * 1.2, motor_l.k * 1.3, m.ke, m.km * 0.9, m.ra * 1.1, m.la).unwrap();
    let with = |buck: [ddwmr_core::Buck; 2], motor: [ddwmr_core::Motor; 2]| Params { buck, motor, ..paper };
    for (name, stage) in [("ideal", PowerStage::ideal()), ("prototype", PowerStage::prototype())] {
        for (r_scale, e_scale) in [(1.0, 1.0), (0.5, 0.75)] {
            let mixed =
                wheel_states(stage, with([right, other_buck], [motor_r, other_motor]), r_scale, e_scale);
            let both_right = wheel_states(stage, with([right, right], [motor_r, motor_r]), r_scale, e_scale);
            let both_other = wheel_states(
                stage,
                with([other_buck, other_buck], [other_motor, other_motor]),
                r_scale,
                e_scale,
            );
            for (k, ((m, r), o)) in mixed.iter().zip(&both_right).zip(&both_other).enumerate() {
                assert_eq!(m[0], r[0], "{name} R×{r_scale}: right wheel, step {k}");
                assert_eq!(m[1], o[1], "{name} R×{r_scale}: left wheel, step {k}");
            }
            // And the two wheels really differ.
            assert_ne!(mixed[3_999][0], mixed[3_999][1], "{name}");
        }
    }
}
