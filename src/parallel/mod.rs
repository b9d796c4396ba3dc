//! Distributed memory: the communicator, the slab decomposition and the
//! ghost (halo) exchange between ranks.
//!
//! A run that no MPI launcher started is a single rank ([`world`]) and
//! every collective is the identity. A run started by `mpirun -np N
//! dropsph run CASE` (see docs/cluster.md) loads MPI and decomposes the domain into N boxes by
//! recursive coordinate bisection ([`decomp`]), balanced by particle count
//! at every neighbour-list rebuild; each rank integrates the particles of
//! its box and receives *ghost* copies of the particles of other boxes
//! within the list radius, periodic images included ([`ghosts`]). Every quantity that is global (the time step, the rebuild
//! decision, diagnostics, the stop on instability) is reduced over ranks,
//! so all ranks take the same steps. Each rank uses its rayon threads
//! inside (hybrid MPI + threads).
//!
//! The MPI calls go through a small C shim (`mpi_shim.c`, compiled into a
//! shared library with `mpicc` by build.rs and loaded only under a
//! launcher), so no bindings generator is needed, any MPI library works,
//! and one build serves serial and MPI runs.

pub mod decomp;
pub mod ghosts;
mod mpi;

/// Whether this build can run under `mpirun` (build.rs found `mpicc`).
pub const MPI_BUILT: bool = mpi::BUILT;

/// Whether an MPI launcher started this process: OpenMPI, MPICH / Intel
/// MPI (Hydra's PMI) or a PMIx launcher set these; `DROPSPH_MPI=1` starts
/// MPI anyway (a singleton), `DROPSPH_MPI=0` never.
pub fn launched_by_mpi() -> bool {
    match std::env::var("DROPSPH_MPI").as_deref() {
        Ok("1") => return true,
        Ok("0") => return false,
        _ => {}
    }
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

use crate::particles::{HaloFields, Particles};
use std::sync::OnceLock;

/// Copies the given fields from the owned originals to every halo copy:
/// the MPI ghosts from their ranks ([`ghosts::exchange`]), then the local
/// periodic and mirror images ([`Particles::refresh_local_halo`]).
pub fn refresh_halo<const D: usize>(p: &mut Particles<D>, fields: HaloFields) {
    if p.ghosts.is_active() {
        ghosts::exchange(p, fields);
    }
    p.refresh_local_halo(fields);
}

/// The processes of a run.
#[derive(Debug)]
pub struct Comm {
    rank: usize,
    size: usize,
}

static WORLD: OnceLock<Comm> = OnceLock::new();
/// Whether MPI was started (and so must be finalized).
static STARTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Starts MPI where a launcher started this process ([`launched_by_mpi`];
/// a build without MPI then stops with the reason) and returns the world
/// communicator. Call once, early in `main`.
pub fn init() -> &'static Comm {
    WORLD.get_or_init(|| {
        if !launched_by_mpi() {
            return Comm { rank: 0, size: 1 };
        }
        let (rank, size) = mpi::init();
        STARTED.store(true, std::sync::atomic::Ordering::SeqCst);
        Comm { rank, size }
    })
}

/// The world communicator (a single rank if [`init`] was not called).
pub fn world() -> &'static Comm {
    WORLD.get_or_init(|| Comm { rank: 0, size: 1 })
}

/// Ends MPI (where [`init`] started it).
pub fn finalize() {
    if STARTED.load(std::sync::atomic::Ordering::SeqCst) {
        mpi::finalize();
    }
}

/// Stops every rank at once (after an error on one of them).
pub fn abort(code: i32) -> ! {
    if world().size > 1 {
        mpi::abort(code);
    }
    std::process::exit(code)
}

impl Comm {
    pub fn rank(&self) -> usize {
        self.rank
    }
    pub fn size(&self) -> usize {
        self.size
    }
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }
    pub fn is_parallel(&self) -> bool {
        self.size > 1
    }

    /// Element-wise sum over ranks, in place.
    pub fn sum_f64(&self, v: &mut [f64]) {
        self.reduce_f64(v, 0);
    }
    /// Element-wise maximum over ranks, in place.
    pub fn max_f64(&self, v: &mut [f64]) {
        self.reduce_f64(v, 1);
    }
    /// Element-wise minimum over ranks, in place.
    pub fn min_f64(&self, v: &mut [f64]) {
        self.reduce_f64(v, 2);
    }
    fn reduce_f64(&self, v: &mut [f64], op: i32) {
        if self.size > 1 && !v.is_empty() {
            mpi::allreduce_f64(v, op);
        }
    }
    /// Element-wise sum over ranks of integers, in place.
    pub fn sum_i64(&self, v: &mut [i64]) {
        self.reduce_i64(v, 0);
    }
    pub fn max_i64(&self, v: &mut [i64]) {
        self.reduce_i64(v, 1);
    }
    fn reduce_i64(&self, v: &mut [i64], op: i32) {
        if self.size > 1 && !v.is_empty() {
            mpi::allreduce_i64(v, op);
        }
    }
    /// Whether `x` holds on any rank.
    pub fn any(&self, x: bool) -> bool {
        let mut v = [x as i64];
        self.max_i64(&mut v);
        v[0] != 0
    }
    /// `send[r]` goes to rank r; returns what each rank sent here.
    pub fn alltoallv(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), self.size);
        if self.size == 1 {
            return send;
        }
        mpi::alltoallv(send)
    }
    /// Every rank's `mine`, in rank order, on every rank.
    pub fn allgatherv(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        if self.size == 1 {
            return vec![mine];
        }
        mpi::allgatherv(&mine)
    }
    /// Root's `buf` on every rank.
    pub fn bcast(&self, buf: Vec<u8>, root: usize) -> Vec<u8> {
        if self.size == 1 {
            return buf;
        }
        mpi::bcast(buf, root, self.rank)
    }
    pub fn barrier(&self) {
        if self.size > 1 {
            mpi::barrier();
        }
    }
}
