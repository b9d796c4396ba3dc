//! Migration of particles between slabs and the ghost exchange.
//!
//! **Migration** (at each neighbour-list rebuild): every owned particle
//! whose x lies in another rank's slab is sent there with all its fields.
//!
//! **Ghosts**: every owned particle within the list radius of another slab
//! (periodic images along x included, with their shift) is sent to that
//! rank, which appends it to its halo marked [`REMOTE`]. The send lists
//! and the receive ranges are the [`GhostPlan`]; each
//! [`Particles::refresh_halo`] runs [`exchange`] first, which sends the
//! fields that refresh names (the same fields a local periodic copy
//! takes), so a pass reads the same neighbour values as in a serial run.
//! Local periodic and mirror copies along the other axes may copy a ghost:
//! they are refreshed after it.

use super::Comm;
use super::decomp::Slabs;
use crate::checkpoint::{Decoder, Encoder};
use crate::particles::{FLUID, HaloFields, Particles};

/// `halo_src` of a ghost received from another rank.
pub const REMOTE: u32 = u32::MAX;

/// Wall time spent in ghost refreshes ([`exchange`]) and in migration
/// and ghost building at rebuilds, in nanoseconds (for the benchmark's
/// halo share).
pub static EXCHANGE_NS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
pub static REBUILD_COMM_NS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn add_ns(c: &std::sync::atomic::AtomicU64, t: std::time::Instant) {
    c.fetch_add(
        t.elapsed().as_nanos() as u64,
        std::sync::atomic::Ordering::Relaxed,
    );
}

/// Who gets which owned particles, and where the received ghosts are.
#[derive(Clone, Debug, Default)]
pub struct GhostPlan<const D: usize> {
    /// Per destination rank: (owned index, shift along x) of each ghost sent.
    pub send: Vec<Vec<(u32, f64)>>,
    /// Per source rank: (first entry, count) of its ghosts in this rank's
    /// arrays.
    pub recv: Vec<(usize, usize)>,
}

impl<const D: usize> GhostPlan<D> {
    pub fn is_active(&self) -> bool {
        !self.send.is_empty()
    }
}

/// Sends the owned particles that left this rank's slab to their owners and
/// appends the ones that arrived (the halo must be clear).
pub fn migrate<const D: usize>(comm: &Comm, p: &mut Particles<D>, slabs: &Slabs) {
    let t0 = std::time::Instant::now();
    let me = comm.rank();
    let n = p.n_owned;
    let mut dest: Vec<Vec<u32>> = vec![Vec::new(); comm.size()];
    let mut keep = vec![true; n];
    for i in 0..n {
        let r = slabs.owner(p.x[i][0]);
        if r != me {
            dest[r].push(i as u32);
            keep[i] = false;
        }
    }
    let send: Vec<Vec<u8>> = dest
        .iter()
        .map(|idx| {
            let mut e = Encoder::default();
            p.subset(idx).save_owned(&mut e);
            e.buf
        })
        .collect();
    p.retain_owned(&keep);
    for (r, bytes) in comm.alltoallv(send).into_iter().enumerate() {
        if r == me {
            continue;
        }
        let mut d = Decoder::new(&bytes);
        match Particles::<D>::load_owned(&mut d) {
            Ok(q) => p.append_owned(q),
            Err(e) => {
                eprintln!("error: rank {me}: particles from rank {r} cannot be read: {e}");
                super::abort(1);
            }
        }
    }
    add_ns(&REBUILD_COMM_NS, t0);
}

/// Builds the ghosts along x: remote copies (into `p`, marked [`REMOTE`])
/// and, for a periodic x (`periodic` = the domain's x range), this rank's
/// own periodic images; sets the plan.
pub fn build<const D: usize>(
    comm: &Comm,
    p: &mut Particles<D>,
    slabs: &Slabs,
    radius: f64,
    periodic: Option<(f64, f64)>,
) {
    let t0 = std::time::Instant::now();
    let me = comm.rank();
    let n = p.n_owned;
    let mut send: Vec<Vec<(u32, f64)>> = vec![Vec::new(); comm.size()];
    let l = periodic.map(|(lo, hi)| hi - lo);
    let shifts: &[f64] = match &l {
        Some(l) => &[0.0, *l, -*l],
        None => &[0.0],
    };
    let shifts = shifts.to_vec();
    for i in 0..n {
        let x0 = p.x[i][0];
        for &s in &shifts {
            for r in slabs.near(x0 + s, radius, periodic) {
                if r == me && s == 0.0 {
                    continue;
                }
                if r == me {
                    let mut sh = [0.0; D];
                    sh[0] = s;
                    p.push_halo(i, sh);
                } else {
                    send[r].push((i as u32, s));
                }
            }
        }
    }
    let np = p.nphase;
    let bytes: Vec<Vec<u8>> = send
        .iter()
        .map(|list| {
            let mut e = Encoder::default();
            for &(i, s) in list {
                let i = i as usize;
                let mut x = p.x[i];
                x[0] += s;
                put_vec(&mut e, &x);
                put_vec(&mut e, &p.v[i]);
                put_vec(&mut e, &p.a[i]);
                e.f64(p.m[i]);
                e.f64(p.rho[i]);
                e.f64(p.vol[i]);
                e.f64(p.p[i]);
                e.u8(p.phase[i]);
                e.u8(p.kind[i]);
                e.u32(p.id[i]);
                for k in 0..np {
                    put_vec(&mut e, &p.normal[i * np + k]);
                    e.f64(p.nmag[i * np + k]);
                    e.f64(p.cfrac[i * np + k]);
                    e.f64(p.pwall[i * np + k]);
                }
                e.f64(p.curv[i]);
                e.u8(p.dominant[i]);
            }
            e.buf
        })
        .collect();
    let got = comm.alltoallv(bytes);
    let mut recv = Vec::with_capacity(comm.size());
    for (src, b) in got.into_iter().enumerate() {
        let first = p.len();
        let mut d = Decoder::new(&b);
        let mut count = 0;
        while !d.is_done() {
            let r = (|| -> Result<(), crate::checkpoint::CheckpointError> {
                let x = get_vec::<D>(&mut d)?;
                let v = get_vec::<D>(&mut d)?;
                let a = get_vec::<D>(&mut d)?;
                let (m, rho, vol, pr) = (d.f64()?, d.f64()?, d.f64()?, d.f64()?);
                let (phase, kind, id) = (d.u8()?, d.u8()?, d.u32()?);
                let mut per = Vec::with_capacity(np);
                for _ in 0..np {
                    per.push((get_vec::<D>(&mut d)?, d.f64()?, d.f64()?, d.f64()?));
                }
                let (curv, dominant) = (d.f64()?, d.u8()?);
                p.push_ghost(
                    x,
                    v,
                    a,
                    [m, rho, vol, pr],
                    [phase, kind],
                    id,
                    &per,
                    curv,
                    dominant,
                );
                Ok(())
            })();
            if let Err(e) = r {
                eprintln!("error: rank {me}: ghosts from rank {src} cannot be read: {e}");
                super::abort(1);
            }
            count += 1;
        }
        recv.push((first, count));
    }
    p.ghosts = GhostPlan { send, recv };
    add_ns(&REBUILD_COMM_NS, t0);
}

fn put_vec<const D: usize>(e: &mut Encoder, a: &[f64; D]) {
    for x in a {
        e.f64(*x);
    }
}

fn get_vec<const D: usize>(
    d: &mut Decoder,
) -> Result<[f64; D], crate::checkpoint::CheckpointError> {
    let mut a = [0.0; D];
    for x in a.iter_mut() {
        *x = d.f64()?;
    }
    Ok(a)
}

/// Sends the named fields of the owned particles in the plan's send lists
/// and writes them into the ghosts received (part of
/// [`Particles::refresh_halo`]).
pub fn exchange<const D: usize>(p: &mut Particles<D>, fields: HaloFields) {
    let t0 = std::time::Instant::now();
    let comm = super::world();
    let np = p.nphase;
    let plan = std::mem::take(&mut p.ghosts);
    let bytes: Vec<Vec<u8>> = plan
        .send
        .iter()
        .map(|list| {
            let mut e = Encoder::default();
            for &(i, s) in list {
                let i = i as usize;
                match fields {
                    HaloFields::Kinematics => {
                        let mut x = p.x[i];
                        x[0] += s;
                        put_vec(&mut e, &x);
                        put_vec(&mut e, &p.v[i]);
                        e.u8(p.kind[i]);
                    }
                    HaloFields::Thermo => {
                        e.f64(p.rho[i]);
                        e.f64(p.vol[i]);
                        e.f64(p.p[i]);
                    }
                    HaloFields::Wall => {
                        e.f64(p.p[i]);
                        put_vec(&mut e, &p.v[i]);
                        for q in 0..np {
                            e.f64(p.cfrac[i * np + q]);
                            e.f64(p.pwall[i * np + q]);
                        }
                    }
                    HaloFields::Normals => {
                        for q in 0..np {
                            put_vec(&mut e, &p.normal[i * np + q]);
                            e.f64(p.nmag[i * np + q]);
                        }
                    }
                }
            }
            e.buf
        })
        .collect();
    let got = comm.alltoallv(bytes);
    for (r, b) in got.iter().enumerate() {
        let (first, count) = plan.recv[r];
        let mut d = Decoder::new(b);
        let ok = (|| -> Result<(), crate::checkpoint::CheckpointError> {
            for g in first..first + count {
                match fields {
                    HaloFields::Kinematics => {
                        p.x[g] = get_vec(&mut d)?;
                        p.v[g] = get_vec(&mut d)?;
                        p.kind[g] = d.u8()?;
                    }
                    HaloFields::Thermo => {
                        p.rho[g] = d.f64()?;
                        p.vol[g] = d.f64()?;
                        p.p[g] = d.f64()?;
                    }
                    HaloFields::Wall => {
                        let (pr, v) = (d.f64()?, get_vec::<D>(&mut d)?);
                        let mut cp = [(0.0, 0.0); crate::particles::MAX_PHASES];
                        for c in cp.iter_mut().take(np) {
                            *c = (d.f64()?, d.f64()?);
                        }
                        // as a local copy: wall (and buffer) values only
                        if p.kind[g] != FLUID {
                            p.p[g] = pr;
                            p.v[g] = v;
                            for q in 0..np {
                                p.cfrac[g * np + q] = cp[q].0;
                                p.pwall[g * np + q] = cp[q].1;
                            }
                        }
                    }
                    HaloFields::Normals => {
                        for q in 0..np {
                            p.normal[g * np + q] = get_vec(&mut d)?;
                            p.nmag[g * np + q] = d.f64()?;
                        }
                    }
                }
            }
            Ok(())
        })();
        if let Err(e) = ok {
            eprintln!(
                "error: rank {}: a ghost refresh from rank {r} cannot be read: {e}",
                comm.rank()
            );
            super::abort(1);
        }
    }
    p.ghosts = plan;
    add_ns(&EXCHANGE_NS, t0);
}
