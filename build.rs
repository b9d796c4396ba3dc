//! With the `mpi` feature: compiles the MPI shim (src/parallel/mpi_shim.c)
//! with the system's `mpicc` and links the MPI library it names. Without
//! the feature: nothing.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/parallel/mpi_shim.c");
    println!("cargo:rerun-if-env-changed=MPICC");
    if std::env::var_os("CARGO_FEATURE_MPI").is_none() {
        return;
    }
    let mpicc = std::env::var("MPICC").unwrap_or_else(|_| "mpicc".into());
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let obj = out.join("mpi_shim.o");
    let run = |cmd: &mut Command, what: &str| {
        let s = cmd.status().unwrap_or_else(|e| {
            panic!("the mpi feature needs {what} (`{mpicc}`): {e}; install OpenMPI or MPICH (see docs/cluster.md) or set MPICC")
        });
        assert!(s.success(), "{what} failed");
    };
    run(
        Command::new(&mpicc)
            .args(["-O2", "-fPIC", "-c", "src/parallel/mpi_shim.c", "-o"])
            .arg(&obj),
        "the MPI C compiler wrapper",
    );
    run(
        Command::new("ar")
            .arg("crs")
            .arg(out.join("libdsph_mpi.a"))
            .arg(&obj),
        "ar",
    );
    println!("cargo:rustc-link-search=native={}", out.display());
    println!("cargo:rustc-link-lib=static=dsph_mpi");
    // the link line of the MPI library: OpenMPI `--showme:link`, MPICH
    // `-link_info` (its first word is the compiler)
    let flags = ["--showme:link", "-link_info"].iter().find_map(|f| {
        let o = Command::new(&mpicc).arg(f).output().ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).into_owned())
    });
    let flags = flags.expect("cannot get the MPI link flags from mpicc");
    for w in flags.split_whitespace() {
        if let Some(d) = w.strip_prefix("-L") {
            println!("cargo:rustc-link-search=native={d}");
            println!("cargo:rustc-link-arg=-Wl,-rpath,{d}");
        } else if let Some(l) = w.strip_prefix("-l") {
            println!("cargo:rustc-link-lib={l}");
        } else if w.starts_with("-Wl,") || w == "-pthread" {
            println!("cargo:rustc-link-arg={w}");
        }
    }
}
