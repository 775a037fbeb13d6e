//! The plant's load-scale reservations (found by mutation testing, docs/mutants.md): a reserved
//! scale switches to tables equal to the ones a fresh computation makes, reserving is
//! idempotent and ignores scales it cannot use, and a load factor is the same physics as a
//! converter built with the scaled resistance. For the ideal and the diode power stage.

use ddwmr_core::plant::{Plant, PowerStage, Rectifier};
use ddwmr_core::{Params, PlantModel, Pose};

const RATE: f64 = 50_000.0;

fn stages() -> [(&'static str, PowerStage); 3] {
    [
        ("ideal", PowerStage::ideal()),
        ("prototype", PowerStage::prototype()),
        ("synchronous", PowerStage { rectifier: Rectifier::Synchronous, ..PowerStage::prototype() }),
    ]
}

fn plant(stage: PowerStage, params: Params, reserved: &[f64]) -> Plant {
    let mut p = Plant::with_power_stage(PlantModel::Coupled, params, stage, RATE, Pose::default()).unwrap();
    for &s in reserved {
        p.reserve_load_scale(s);
    }
    p.validate_reserved().unwrap();
    p
}

/// Steps `p` with a fixed switch pattern (both converters, different duty) and returns every
/// state; the load factor `r` is set on both wheels after a tenth of the steps (the supply
/// factors kept).
fn drive(p: &mut Plant, r: f64, steps: u32) -> Vec<[f64; 10]> {
    (0..steps)
        .map(|k| {
            if k == steps / 10 {
                p.set_scales([r; 2], p.scales().1);
            }
            p.step([f64::from(u8::from(k % 5 < 3)), f64::from(u8::from(k % 7 < 2))]);
            let s = p.state();
            [s.i[0], s.i[1], s.v[0], s.v[1], s.ia[0], s.ia[1], s.omega[0], s.omega[1], s.pose.x, s.pose.phi]
        })
        .collect()
}

#[test]
fn reserving_a_scale_again_or_an_unusable_one_changes_nothing() {
    for (name, stage) in stages() {
        let once = plant(stage, Params::default(), &[0.5, 2.0]);
        // The same scale nine times (more than there are slots) and then another: the other one
        // still gets a slot.
        let mut again = [0.5; 10];
        again[9] = 2.0;
        assert_eq!(plant(stage, Params::default(), &again), once, "{name}: reserving 0.5 again");
        let fresh = plant(stage, Params::default(), &[]);
        for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
            assert_eq!(plant(stage, Params::default(), &[bad]), fresh, "{name}: reserving {bad}");
        }
    }
}

#[test]
fn a_reserved_scale_steps_as_a_freshly_computed_one() {
    // The second scale of each pair has a lower resistance, so faster dynamics and more
    // squarings: reserved after the first, it raises the count, and the first one's tables must
    // be recomputed with it to equal the ones a plant that never reserved the first makes when
    // the load changes.
    for (name, stage) in stages() {
        for (r, other) in [(2.0, 0.02), (0.02, 0.01)] {
            let a = drive(&mut plant(stage, Params::default(), &[r, other]), r, 3_000);
            let b = drive(&mut plant(stage, Params::default(), &[other]), r, 3_000);
            assert_eq!(a, b, "{name}: load factor {r}");
            let nominal = drive(&mut plant(stage, Params::default(), &[r, other]), 1.0, 3_000);
            assert_ne!(a[2_999], nominal[2_999], "{name}: load factor {r} had no effect");
        }
    }
}

#[test]
fn a_load_factor_is_a_converter_with_the_scaled_resistance() {
    // R·0.5 is exact in binary, so both plants build their tables from the same numbers and
    // must step identically; with different wheels (the paper's) so a swapped wheel shows.
    for (name, stage) in stages() {
        let mut scaled_params = Params::default();
        for b in &mut scaled_params.buck {
            b.r *= 0.5;
        }
        let mut by_factor = plant(stage, Params::default(), &[0.5]);
        by_factor.set_scales([0.5; 2], [1.0; 2]);
        let mut by_value = plant(stage, scaled_params, &[]);
        assert_eq!(drive(&mut by_factor, 0.5, 2_000), drive(&mut by_value, 1.0, 2_000), "{name}");
    }
}

#[test]
fn set_scales_ignores_unusable_load_factors_and_loses_the_supply_on_bad_ones() {
    for (name, stage) in stages() {
        let mut p = plant(stage, Params::default(), &[]);
        let untouched = p;
        // Load factors that are not finite and > 0 leave R as it was; supply factors that are
        // not finite and ≥ 0 mean the supply is lost (factor 0).
        for (r, e) in [([0.0, -0.5], [-2.0, f64::NAN]), ([f64::NAN, f64::INFINITY], [f64::INFINITY, -0.5])] {
            p.set_scales(r, e);
            assert_eq!(p.scales(), ([1.0; 2], [0.0; 2]), "{name}: {r:?} {e:?}");
        }
        // With the supply lost, closing the switches drives no current: the plant stays at rest.
        p.step([1.0, 1.0]);
        assert_eq!(p.state(), untouched.state(), "{name}: a lost supply still drove the converters");
        // A valid factor is taken as given, per wheel; the supply's is the applied E's.
        p.set_scales([1.0, 1.0], [0.5, 0.25]);
        assert_eq!(p.scales(), ([1.0; 2], [0.5, 0.25]), "{name}");
        let mut half = plant(stage, Params::default(), &[]);
        let mut by_value = Params::default();
        by_value.buck[0].e *= 0.5;
        by_value.buck[1].e *= 0.25;
        let mut scaled = plant(stage, by_value, &[]);
        half.set_scales([1.0; 2], [0.5, 0.25]);
        // E enters the tables (Γ) when it is a parameter and the input when it is a factor:
        // equal to rounding.
        let (a, b) = (drive(&mut half, 1.0, 500), drive(&mut scaled, 1.0, 500));
        let worst = a
            .iter()
            .zip(&b)
            .flat_map(|(x, y)| x.iter().zip(y))
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs() / y.abs().max(1e-3)));
        assert!(worst < 1e-12, "{name}: E·factor differs from the scaled E by {worst:e}");
    }
}

#[test]
fn load_and_supply_checks_name_the_wheel_they_check() {
    use ddwmr_core::Reason;
    // The left converter's load is 1000 times lower: for the ideal converter some factor is
    // too small for the left wheel's tables and still fine for the right's.
    let mut params = Params::default();
    params.buck[1].r = params.buck[0].r / 1000.0;
    for (name, stage) in stages() {
        let p = plant(stage, params, &[]);
        for j in 0..2 {
            let e = p.check_load_scale(j, -0.5).unwrap_err();
            assert_eq!((e.param, e.index, e.reason), ("R", Some(j), Reason::NotPositive), "{name}");
            let e = p.check_supply_scale(j, -0.5).unwrap_err();
            assert_eq!((e.param, e.index, e.reason), ("E", Some(j), Reason::Negative), "{name}");
            let e = p.check_supply_scale(j, 1e308).unwrap_err();
            assert_eq!((e.param, e.index, e.value), ("E", Some(j), 1e308), "{name}: E·factor overflows");
            assert!(p.check_supply_scale(j, 0.0).is_ok() && p.check_supply_scale(j, 2.0).is_ok());
        }
        // A supply factor that overflows the left supply only (E = 10³⁰⁰ V there).
        let mut huge = params;
        huge.buck[1].e = 1e300;
        let q = plant(stage, huge, &[]);
        assert!(q.check_supply_scale(0, 1e10).is_ok(), "{name}");
        let e = q.check_supply_scale(1, 1e10).unwrap_err();
        assert_eq!((e.param, e.index, e.value), ("E", Some(1), 1e10), "{name}");
        if name != "ideal" {
            // The prototype's switch and inductor resistances keep every load discretisable.
            continue;
        }
        let split = (1..4_000)
            .map(|k| 2f64.powf(-f64::from(k) / 4.0))
            .find(|&s| p.check_load_scale(0, s).is_ok() && p.check_load_scale(1, s).is_err())
            .unwrap_or_else(|| panic!("{name}: no factor between the two wheels' limits"));
        let e = p.check_load_scale(1, split).unwrap_err();
        assert_eq!(
            (e.param, e.index, e.value, e.reason),
            ("R", Some(1), split, Reason::NotDiscretisable),
            "{name}"
        );
    }
}

#[test]
fn accessors_return_the_configuration_and_reset_returns_to_rest() {
    for (name, stage) in stages() {
        for model in [PlantModel::Coupled, PlantModel::Design] {
            let mut params = Params::default();
            params.buck[1].l *= 1.5;
            let start = Pose::new(0.5, -0.25, 0.3);
            let fresh = Plant::with_power_stage(model, params, stage, 40_000.0, start).unwrap();
            let mut p = fresh;
            assert_eq!(
                (p.model(), *p.params(), *p.power_stage(), p.dt()),
                (model, params, stage, 1.0 / 40_000.0)
            );
            p.set_scales([1.0; 2], [0.5, 1.0]);
            for k in 0..500u32 {
                p.step([f64::from(u8::from(k % 3 == 0)), 1.0]);
            }
            assert_ne!(p.state(), fresh.state(), "{name} {model:?}");
            p.reset(start);
            assert_eq!(p, fresh, "{name} {model:?}: reset is the plant as built");
        }
    }
}
