//! Safe wrappers over the C shim (`mpi_shim.c`), loaded at run time.

use std::os::raw::{c_char, c_double, c_int};
use std::sync::OnceLock;

type FnInit = unsafe extern "C" fn(*mut c_int, *mut c_int) -> c_int;
type FnVoid = unsafe extern "C" fn();
type FnInt = unsafe extern "C" fn(c_int);
type FnReduceF64 = unsafe extern "C" fn(*mut c_double, c_int, c_int);
type FnReduceI64 = unsafe extern "C" fn(*mut i64, c_int, c_int);
type FnAlltoallI32 = unsafe extern "C" fn(*const c_int, *mut c_int);
type FnAlltoallv = unsafe extern "C" fn(
    *const c_char,
    *const c_int,
    *const c_int,
    *mut c_char,
    *const c_int,
    *const c_int,
) -> c_int;
type FnAllgatherI32 = unsafe extern "C" fn(c_int, *mut c_int);
type FnAllgatherv =
    unsafe extern "C" fn(*const c_char, c_int, *mut c_char, *const c_int, *const c_int) -> c_int;
type FnBcast = unsafe extern "C" fn(*mut c_char, c_int, c_int) -> c_int;

/// The shim's entry points, resolved from the shared library build.rs
/// compiled (`dlopen` at [`init`]; the library links the MPI it was built
/// with).
struct Shim {
    init: FnInit,
    finalize: FnVoid,
    abort: FnInt,
    barrier: FnVoid,
    allreduce_f64: FnReduceF64,
    allreduce_i64: FnReduceI64,
    alltoall_i32: FnAlltoallI32,
    alltoallv: FnAlltoallv,
    allgather_i32: FnAllgatherI32,
    allgatherv: FnAllgatherv,
    bcast: FnBcast,
}

static SHIM: OnceLock<Shim> = OnceLock::new();

fn shim() -> &'static Shim {
    SHIM.get().expect("MPI used before parallel::init")
}

/// The shim library's bytes, carried by the binary.
#[cfg(dsph_mpi)]
const LIBRARY: Option<&[u8]> = Some(include_bytes!(env!("DSPH_MPI_SHIM")));
#[cfg(not(dsph_mpi))]
const LIBRARY: Option<&[u8]> = None;

/// Whether this build carries the MPI shim (`mpicc` was found by build.rs).
pub const BUILT: bool = LIBRARY.is_some();

/// Writes the shim to a private file, loads it with its MPI library
/// (`RTLD_GLOBAL`: MPI's plugins resolve symbols against it) and resolves
/// the entry points.
fn load() -> Result<Shim, String> {
    let bytes = LIBRARY.ok_or_else(|| {
        "this dropsph was built without MPI (no `mpicc` on the PATH when it was built): install MPI (./.ci/install-mpi, docs/cluster.md), then `touch build.rs && cargo build --release`".to_string()
    })?;
    // an anonymous in-memory file (so a /tmp mounted noexec, common on
    // clusters, does not matter), else a private file in the temp folder
    let (path, temp) = match memory_file(bytes) {
        Some(p) => (p, false),
        None => {
            let p =
                std::env::temp_dir().join(format!("dropsph-mpi-shim-{}.so", std::process::id()));
            std::fs::write(&p, bytes).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            (p, true)
        }
    };
    let cpath = std::ffi::CString::new(path.as_os_str().as_encoded_bytes())
        .map_err(|_| format!("{}: a NUL in the path", path.display()))?;
    // SAFETY: a NUL-terminated path; the library's initialisers are the MPI
    // library's own.
    let handle = unsafe { libc::dlopen(cpath.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
    if temp {
        let _ = std::fs::remove_file(&path);
    }
    if handle.is_null() {
        // SAFETY: dlerror returns a NUL-terminated message or null.
        let why = unsafe {
            let e = libc::dlerror();
            if e.is_null() {
                "unknown".to_string()
            } else {
                std::ffi::CStr::from_ptr(e).to_string_lossy().into_owned()
            }
        };
        return Err(format!(
            "cannot load the MPI shim (is the MPI it was built with still installed?): {why}"
        ));
    }
    macro_rules! sym {
        ($name:literal, $t:ty) => {{
            // SAFETY: a NUL-terminated name from a live handle.
            let f = unsafe { libc::dlsym(handle, concat!($name, "\0").as_ptr().cast()) };
            if f.is_null() {
                return Err(format!("the MPI shim lacks {}", $name));
            }
            // SAFETY: the symbol is the shim's function of this signature
            // (mpi_shim.c).
            unsafe { std::mem::transmute::<*mut libc::c_void, $t>(f) }
        }};
    }
    Ok(Shim {
        init: sym!("dsph_mpi_init", FnInit),
        finalize: sym!("dsph_mpi_finalize", FnVoid),
        abort: sym!("dsph_mpi_abort", FnInt),
        barrier: sym!("dsph_mpi_barrier", FnVoid),
        allreduce_f64: sym!("dsph_mpi_allreduce_f64", FnReduceF64),
        allreduce_i64: sym!("dsph_mpi_allreduce_i64", FnReduceI64),
        alltoall_i32: sym!("dsph_mpi_alltoall_i32", FnAlltoallI32),
        alltoallv: sym!("dsph_mpi_alltoallv", FnAlltoallv),
        allgather_i32: sym!("dsph_mpi_allgather_i32", FnAllgatherI32),
        allgatherv: sym!("dsph_mpi_allgatherv", FnAllgatherv),
        bcast: sym!("dsph_mpi_bcast", FnBcast),
    })
}

fn count(n: usize) -> c_int {
    c_int::try_from(n).unwrap_or_else(|_| {
        eprintln!("error: an MPI message of {n} bytes exceeds 2 GiB; use more ranks");
        abort(1);
        unreachable!()
    })
}

/// `bytes` in a `memfd_create` file, named by its `/proc/self/fd` path
/// (left open for the life of the process); None where that fails.
fn memory_file(bytes: &[u8]) -> Option<std::path::PathBuf> {
    use std::io::Write;
    use std::os::fd::FromRawFd;
    // SAFETY: a NUL-terminated name; the flags are plain bits.
    let fd = unsafe { libc::memfd_create(c"dropsph-mpi-shim".as_ptr(), 0) };
    if fd < 0 {
        return None;
    }
    // SAFETY: fd is a fresh descriptor that this File now owns.
    let mut f = unsafe { std::fs::File::from_raw_fd(fd) };
    f.write_all(bytes).ok()?;
    let path = std::path::PathBuf::from(format!("/proc/self/fd/{fd}"));
    std::mem::forget(f);
    path.exists().then_some(path)
}

/// Loads the shim and starts MPI; the rank and the number of ranks.
pub fn init() -> (usize, usize) {
    match load() {
        Ok(s) => {
            let _ = SHIM.set(s);
        }
        Err(e) => {
            eprintln!("error: started by an MPI launcher, but {e}");
            std::process::exit(1);
        }
    }
    let (mut r, mut s) = (0, 1);
    // SAFETY: plain out-parameters.
    let e = unsafe { (shim().init)(&mut r, &mut s) };
    if e != 0 {
        eprintln!("error: MPI_Init_thread failed");
        std::process::exit(1);
    }
    (r as usize, s as usize)
}

pub fn finalize() {
    // SAFETY: no arguments; MPI_Finalize is called at most once (guarded in C).
    unsafe { (shim().finalize)() }
}

pub fn abort(code: i32) {
    // SAFETY: no pointers.
    unsafe { (shim().abort)(code) }
}

pub fn barrier() {
    // SAFETY: no pointers.
    unsafe { (shim().barrier)() }
}

pub fn allreduce_f64(v: &mut [f64], op: i32) {
    // SAFETY: v is a valid buffer of v.len() doubles.
    unsafe { (shim().allreduce_f64)(v.as_mut_ptr(), count(v.len()), op) }
}

pub fn allreduce_i64(v: &mut [i64], op: i32) {
    // SAFETY: v is a valid buffer of v.len() i64.
    unsafe { (shim().allreduce_i64)(v.as_mut_ptr(), count(v.len()), op) }
}

fn displs(counts: &[c_int]) -> Vec<c_int> {
    let mut d = Vec::with_capacity(counts.len());
    let mut acc: usize = 0;
    for &c in counts {
        d.push(count(acc));
        acc += c as usize;
    }
    d
}

pub fn alltoallv(send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
    let n = send.len();
    let scounts: Vec<c_int> = send.iter().map(|b| count(b.len())).collect();
    let mut rcounts = vec![0 as c_int; n];
    // SAFETY: both arrays hold one int per rank.
    unsafe { (shim().alltoall_i32)(scounts.as_ptr(), rcounts.as_mut_ptr()) };
    let sdispls = displs(&scounts);
    let rdispls = displs(&rcounts);
    // never an empty Vec: its dangling pointer is 0x1, which OpenMPI reads
    // as MPI_IN_PLACE
    let mut sbuf: Vec<u8> = send.concat();
    sbuf.push(0);
    let total: usize = rcounts.iter().map(|&c| c as usize).sum();
    let mut rbuf = vec![0u8; total.max(1)];
    // SAFETY: buffers and count/displacement arrays are sized as MPI reads them.
    let e = unsafe {
        (shim().alltoallv)(
            sbuf.as_ptr().cast(),
            scounts.as_ptr(),
            sdispls.as_ptr(),
            rbuf.as_mut_ptr().cast(),
            rcounts.as_ptr(),
            rdispls.as_ptr(),
        )
    };
    if e != 0 {
        eprintln!("error: MPI_Alltoallv failed");
        abort(1);
    }
    pieces(&rbuf, &rcounts, &rdispls)
}

/// The received buffer cut into each rank's message.
fn pieces(rbuf: &[u8], counts: &[c_int], displs: &[c_int]) -> Vec<Vec<u8>> {
    counts
        .iter()
        .zip(displs)
        .map(|(&c, &d)| rbuf[d as usize..(d + c) as usize].to_vec())
        .collect()
}

pub fn allgatherv(mine: &[u8]) -> Vec<Vec<u8>> {
    let size = super::world().size();
    let mut counts = vec![0 as c_int; size];
    // SAFETY: counts holds one int per rank.
    unsafe { (shim().allgather_i32)(count(mine.len()), counts.as_mut_ptr()) };
    let d = displs(&counts);
    let total: usize = counts.iter().map(|&c| c as usize).sum();
    let mut rbuf = vec![0u8; total.max(1)];
    // not a dangling pointer for an empty message (see alltoallv)
    let mut sbuf = mine.to_vec();
    sbuf.push(0);
    // SAFETY: as for alltoallv.
    let e = unsafe {
        (shim().allgatherv)(
            sbuf.as_ptr().cast(),
            count(mine.len()),
            rbuf.as_mut_ptr().cast(),
            counts.as_ptr(),
            d.as_ptr(),
        )
    };
    if e != 0 {
        eprintln!("error: MPI_Allgatherv failed");
        abort(1);
    }
    pieces(&rbuf, &counts, &d)
}

pub fn bcast(mut buf: Vec<u8>, root: usize, rank: usize) -> Vec<u8> {
    let mut len = [if rank == root { buf.len() as i64 } else { 0 }];
    allreduce_i64(&mut len, 1);
    buf.resize(len[0] as usize, 0);
    if buf.is_empty() {
        return buf;
    }
    // SAFETY: buf holds len bytes on every rank.
    let e = unsafe { (shim().bcast)(buf.as_mut_ptr().cast(), count(buf.len()), root as c_int) };
    if e != 0 {
        eprintln!("error: MPI_Bcast failed");
        abort(1);
    }
    buf
}
