//! Runtime pieces that do not depend on a clock: rate groups.

pub mod rates;
