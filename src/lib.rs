//! dropsph — a weakly compressible multiphase SPH solver for liquid
//! droplets in air streams (see README.md and DESIGN.md).
//!
//! Data flows one way: case file ([`case`]) → particles ([`particles`]) →
//! time loop ([`sim`], [`integrate`]: neighbours ([`neighbors`]) → density →
//! pressure → normals/curvature → forces ([`physics`])) → diagnostics →
//! writers ([`output`]). [`run`] drives a case from the command line,
//! [`verify`] holds the analytic verification cases, [`bench`] the
//! throughput benchmark.

// Index loops over the D components of small vectors read more clearly than
// iterator chains; negated comparisons are deliberate (they reject NaN).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod boundary;
pub mod case;
pub mod checkpoint;
pub mod geometry;
pub mod integrate;
pub mod kernel;
pub mod measure;
pub mod neighbors;
pub mod output;
pub mod parallel;
pub mod particles;
pub mod physics;
pub mod refine;
pub mod report;
pub mod run;
pub mod sim;
pub mod simd;
pub mod sweep;
pub mod vector;
pub mod verify;
