//! Safe wrappers over the C shim (`mpi_shim.c`).

use std::os::raw::{c_char, c_double, c_int};

unsafe extern "C" {
    fn dsph_mpi_init(rank: *mut c_int, size: *mut c_int) -> c_int;
    fn dsph_mpi_finalize();
    fn dsph_mpi_abort(code: c_int);
    fn dsph_mpi_barrier();
    fn dsph_mpi_allreduce_f64(buf: *mut c_double, n: c_int, op: c_int);
    fn dsph_mpi_allreduce_i64(buf: *mut i64, n: c_int, op: c_int);
    fn dsph_mpi_alltoall_i32(send: *const c_int, recv: *mut c_int);
    fn dsph_mpi_alltoallv(
        sbuf: *const c_char,
        scounts: *const c_int,
        sdispls: *const c_int,
        rbuf: *mut c_char,
        rcounts: *const c_int,
        rdispls: *const c_int,
    ) -> c_int;
    fn dsph_mpi_allgather_i32(mine: c_int, all: *mut c_int);
    fn dsph_mpi_allgatherv(
        sbuf: *const c_char,
        scount: c_int,
        rbuf: *mut c_char,
        rcounts: *const c_int,
        rdispls: *const c_int,
    ) -> c_int;
    fn dsph_mpi_bcast(buf: *mut c_char, n: c_int, root: c_int) -> c_int;
}

fn count(n: usize) -> c_int {
    c_int::try_from(n).unwrap_or_else(|_| {
        eprintln!("error: an MPI message of {n} bytes exceeds 2 GiB; use more ranks");
        abort(1);
        unreachable!()
    })
}

pub fn init() -> (usize, usize) {
    let (mut r, mut s) = (0, 1);
    // SAFETY: plain out-parameters.
    let e = unsafe { dsph_mpi_init(&mut r, &mut s) };
    if e != 0 {
        eprintln!("error: MPI_Init_thread failed");
        std::process::exit(1);
    }
    (r as usize, s as usize)
}

pub fn finalize() {
    // SAFETY: no arguments; MPI_Finalize is called at most once (guarded in C).
    unsafe { dsph_mpi_finalize() }
}

pub fn abort(code: i32) {
    // SAFETY: no pointers.
    unsafe { dsph_mpi_abort(code) }
}

pub fn barrier() {
    // SAFETY: no pointers.
    unsafe { dsph_mpi_barrier() }
}

pub fn allreduce_f64(v: &mut [f64], op: i32) {
    // SAFETY: v is a valid buffer of v.len() doubles.
    unsafe { dsph_mpi_allreduce_f64(v.as_mut_ptr(), count(v.len()), op) }
}

pub fn allreduce_i64(v: &mut [i64], op: i32) {
    // SAFETY: v is a valid buffer of v.len() i64.
    unsafe { dsph_mpi_allreduce_i64(v.as_mut_ptr(), count(v.len()), op) }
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
    unsafe { dsph_mpi_alltoall_i32(scounts.as_ptr(), rcounts.as_mut_ptr()) };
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
        dsph_mpi_alltoallv(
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
    unsafe { dsph_mpi_allgather_i32(count(mine.len()), counts.as_mut_ptr()) };
    let d = displs(&counts);
    let total: usize = counts.iter().map(|&c| c as usize).sum();
    let mut rbuf = vec![0u8; total.max(1)];
    // not a dangling pointer for an empty message (see alltoallv)
    let mut sbuf = mine.to_vec();
    sbuf.push(0);
    // SAFETY: as for alltoallv.
    let e = unsafe {
        dsph_mpi_allgatherv(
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
    let e = unsafe { dsph_mpi_bcast(buf.as_mut_ptr().cast(), count(buf.len()), root as c_int) };
    if e != 0 {
        eprintln!("error: MPI_Bcast failed");
        abort(1);
    }
    buf
}
