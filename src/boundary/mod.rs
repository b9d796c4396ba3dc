//! Boundaries other than periodic ones (those live in [`crate::neighbors`]).
//!
//! * [`walls`]: solid walls as fixed dummy particles (Adami, Hu & Adams
//!   2012) with the Lennard-Jones-like repulsion of Monaghan (1994), sliding
//!   walls with a prescribed, switchable velocity, and the count of fluid
//!   particles that crossed a wall.

pub mod walls;

pub use walls::{WallGeometry, WallSpec, WallState, Walls};
