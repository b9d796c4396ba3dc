//! Measurements of the droplet experiment: extents as seen in the x–y
//! observation plane ([`droplet`]), dimensionless numbers and the
//! correlations they are compared with ([`numbers`]).

pub mod droplet;
pub mod numbers;
