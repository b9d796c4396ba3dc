//! Boundaries other than periodic ones (those live in [`crate::neighbors`]).
//!
//! * [`walls`]: solid walls as fixed dummy particles (Adami, Hu & Adams
//!   2012) with the Lennard-Jones-like repulsion of Monaghan (1994), sliding
//!   walls with a prescribed, switchable velocity, and the count of fluid
//!   particles that crossed a wall;
//! * [`open`]: inlet and outlet buffer zones controlled by markers, where
//!   particles are created and removed at the physical flow rate.

pub mod open;
pub mod walls;

pub use open::{OpenBoundaries, OpenKind, OpenSpec, OpenStats};
pub use walls::{WallGeometry, WallSpec, WallState, Walls};
