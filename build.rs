//! The MPI shim: where an MPI compiler wrapper (`mpicc`, or `$MPICC`) is on
//! the PATH, compiles src/parallel/mpi_shim.c into a shared library that
//! the binary carries and loads at run time, only when `mpirun` (or
//! another MPI launcher) started it. So one build serves serial runs and
//! MPI runs, and no MPI library is linked into the program. Without
//! `mpicc` the build runs on one rank and says so; `--features mpi` makes
//! a missing `mpicc` an error instead. `DROPSPH_NO_MPI=1` leaves MPI out.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/parallel/mpi_shim.c");
    println!("cargo:rerun-if-env-changed=MPICC");
    println!("cargo:rerun-if-env-changed=DROPSPH_NO_MPI");
    println!("cargo::rustc-check-cfg=cfg(dsph_mpi)");
    let required = std::env::var_os("CARGO_FEATURE_MPI").is_some();
    if std::env::var("DROPSPH_NO_MPI").is_ok_and(|v| v == "1") {
        assert!(!required, "--features mpi and DROPSPH_NO_MPI=1 contradict");
        return;
    }
    let mpicc = std::env::var("MPICC").unwrap_or_else(|_| "mpicc".into());
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("libdsph_mpi.so");
    let built = Command::new(&mpicc)
        .args(["-O2", "-fPIC", "-shared", "src/parallel/mpi_shim.c", "-o"])
        .arg(&out)
        .status();
    match built {
        Ok(s) if s.success() => {
            println!("cargo:rustc-cfg=dsph_mpi");
            println!("cargo:rustc-env=DSPH_MPI_SHIM={}", out.display());
        }
        Ok(s) if required => {
            panic!("`{mpicc}` failed to compile src/parallel/mpi_shim.c ({s})")
        }
        Ok(s) => println!(
            "cargo:warning=`{mpicc}` failed to compile src/parallel/mpi_shim.c ({s}): this build runs on one rank only"
        ),
        Err(e) if required => panic!(
            "the mpi feature needs an MPI compiler wrapper (`{mpicc}`): {e}; install OpenMPI or MPICH (./.ci/install-mpi, docs/cluster.md) or set MPICC"
        ),
        Err(_) => {
            println!(
                "cargo:warning=no `{mpicc}` on the PATH: this build runs on one rank only; for mpirun install MPI (./.ci/install-mpi), the next build then finds it"
            );
            // so that MPI installed later (a first `cargo test` before
            // ./.ci/install-mpi) is found by the next build: a file added to
            // a PATH directory, or another PATH, reruns this script
            println!("cargo:rerun-if-env-changed=PATH");
            for dir in std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()) {
                if dir.is_dir() {
                    println!("cargo:rerun-if-changed={}", dir.display());
                }
            }
        }
    }
}
