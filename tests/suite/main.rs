//! The integration tests, one binary: each module is one concern (the
//! file names of the former `tests/*.rs`), and a single binary is linked
//! once and keeps both test threads busy to the end instead of running
//! nine binaries one after the other (docs/testing.md).

mod case_fuzz;
mod channels;
mod contact;
mod droplet;
mod engine;
mod mpi;
mod output_roundtrip;
mod physics;
mod restart;
mod walls;
