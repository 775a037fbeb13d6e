//! The text names of the enumerated options, for front ends (the Python package, scenario
//! files, the command line): one list per option, so that every front end accepts and reports
//! the same names, and an unknown name is a [`Reason::UnknownName`](crate::Reason::UnknownName)
//! error that carries the accepted ones.

use crate::control::ControllerKind;
use crate::error::{lookup, Result};
use crate::params::OmegaRefDot;
use crate::plant::{PlantModel, Rectifier};
use crate::real::Scalar;
use crate::scenario::{Converter, Quantity};
use crate::sensors::{Mount, PoseSource, SpeedSource};

/// An option with stable text names.
pub trait Named: Sized + Copy + PartialEq + 'static {
    /// The parameter an unknown name is reported against.
    const PARAM: &'static str;
    /// The variants, in the order of [`NAMES`](Self::NAMES).
    const VARIANTS: &'static [Self];
    /// Every accepted name.
    const NAMES: &'static [&'static str];

    /// The variant called `name`, or an unknown-name error for [`PARAM`](Self::PARAM).
    fn from_name(name: &str) -> Result<Self> {
        lookup(Self::PARAM, name, Self::NAMES).map(|k| Self::VARIANTS[k])
    }

    /// This variant's name.
    fn name(self) -> &'static str {
        let k = Self::VARIANTS.iter().position(|v| *v == self).unwrap_or(0);
        Self::NAMES[k]
    }
}

impl Named for ControllerKind {
    const PARAM: &'static str = "controller";
    const VARIANTS: &'static [Self] = &[ControllerKind::Switched, ControllerKind::Average];
    const NAMES: &'static [&'static str] = &["switched", "average"];
}

impl Named for PlantModel {
    const PARAM: &'static str = "plant";
    const VARIANTS: &'static [Self] = &[PlantModel::Coupled, PlantModel::Design];
    const NAMES: &'static [&'static str] = &["coupled", "design"];
}

impl Named for OmegaRefDot {
    const PARAM: &'static str = "omega_ref_dot";
    const VARIANTS: &'static [Self] = &[OmegaRefDot::Dirty, OmegaRefDot::Analytic];
    const NAMES: &'static [&'static str] = &["dirty", "analytic"];
}

impl Named for Quantity {
    const PARAM: &'static str = "event.quantity";
    const VARIANTS: &'static [Self] = &[Quantity::R, Quantity::E];
    const NAMES: &'static [&'static str] = &["R", "E"];
}

impl Named for Converter {
    const PARAM: &'static str = "event.converter";
    const VARIANTS: &'static [Self] = &[Converter::Both, Converter::Right, Converter::Left];
    const NAMES: &'static [&'static str] = &["both", "right", "left"];
}

impl Named for Rectifier {
    const PARAM: &'static str = "power_stage.rectifier";
    const VARIANTS: &'static [Self] = &[Rectifier::Synchronous, Rectifier::Diode];
    const NAMES: &'static [&'static str] = &["synchronous", "diode"];
}

impl Named for Scalar {
    const PARAM: &'static str = "precision";
    const VARIANTS: &'static [Self] = &[Scalar::F64, Scalar::F32];
    const NAMES: &'static [&'static str] = &["f64", "f32"];
}

impl Named for PoseSource {
    const PARAM: &'static str = "sensors.pose";
    const VARIANTS: &'static [Self] = &[PoseSource::Truth, PoseSource::Odometry];
    const NAMES: &'static [&'static str] = &["truth", "odometry"];
}

impl Named for SpeedSource {
    const PARAM: &'static str = "sensors.speed";
    const VARIANTS: &'static [Self] = &[SpeedSource::Truth, SpeedSource::Encoder];
    const NAMES: &'static [&'static str] = &["truth", "encoder"];
}

impl Named for Mount {
    const PARAM: &'static str = "sensors.mount";
    const VARIANTS: &'static [Self] = &[Mount::Motor, Mount::Wheel];
    const NAMES: &'static [&'static str] = &["motor", "wheel"];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Reason;

    fn round_trip<T: Named + core::fmt::Debug>() {
        assert_eq!(T::VARIANTS.len(), T::NAMES.len());
        for (v, n) in T::VARIANTS.iter().zip(T::NAMES) {
            assert_eq!(v.name(), *n);
            assert_eq!(T::from_name(n), Ok(*v));
        }
        let e = T::from_name("no such name").unwrap_err();
        assert_eq!((e.param, e.reason), (T::PARAM, Reason::UnknownName { allowed: T::NAMES }));
    }

    #[test]
    fn every_option_round_trips() {
        round_trip::<ControllerKind>();
        round_trip::<PlantModel>();
        round_trip::<OmegaRefDot>();
        round_trip::<Quantity>();
        round_trip::<Converter>();
        round_trip::<crate::plant::Rectifier>();
        round_trip::<Scalar>();
        round_trip::<PoseSource>();
        round_trip::<SpeedSource>();
        round_trip::<Mount>();
        assert_eq!(ControllerKind::from_name("Switched").unwrap_err().reason.id(), "unknown_name");
    }
}
