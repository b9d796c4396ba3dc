//! Migration of particles between boxes and the ghost exchange.
//!
//! **Migration** (at each neighbour-list rebuild): every owned particle
//! whose position lies in another rank's box is sent there with all its
//! fields.
//!
//! **Ghosts**: every owned particle within the list radius of another box
//! (and each of its periodic images within the radius of a box, with the
//! image's shift) is sent to that rank, which appends it to its halo marked
//! [`REMOTE`]; an image that falls in the rank's own box becomes a local
//! halo copy. The send lists and the receive ranges are the
//! [`GhostPlan`]; each [`super::refresh_halo`] runs [`exchange`] first,
//! which sends the fields that refresh names (the same fields a local
//! periodic copy takes), so a pass reads the same neighbour values as in a
//! serial run. Mirror copies at symmetry planes are made locally after the
//! exchange and may copy a ghost: they are refreshed after it. A particle
//! well inside its box (farther than the radius from every face) is not
//! checked against the other boxes.

use super::Comm;
use super::decomp::Decomp;
use crate::checkpoint::{Decoder, Encoder};
use crate::particles::{FLUID, HaloFields, Particles};

pub use crate::particles::{GhostPlan, REMOTE};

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

/// Sends the owned particles that left this rank's box to their owners and
/// appends the ones that arrived (the halo must be clear).
pub fn migrate<const D: usize>(comm: &Comm, p: &mut Particles<D>, decomp: &Decomp<D>) {
    let t0 = std::time::Instant::now();
    let me = comm.rank();
    let n = p.n_owned;
    let mut dest: Vec<Vec<u32>> = vec![Vec::new(); comm.size()];
    let mut keep = vec![true; n];
    for i in 0..n {
        let r = decomp.owner(&p.x[i]);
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

/// Builds the ghosts: remote copies (into `p`, marked [`REMOTE`]) and this
/// rank's own periodic images (`periodic[k]`: the domain's range on a
/// periodic axis k); sets the plan.
pub fn build<const D: usize>(
    comm: &Comm,
    p: &mut Particles<D>,
    decomp: &Decomp<D>,
    radius: f64,
    periodic: [Option<(f64, f64)>; D],
) {
    let t0 = std::time::Instant::now();
    let me = comm.rank();
    let n = p.n_owned;
    let mut send: Vec<Vec<(u32, [f64; D])>> = vec![Vec::new(); comm.size()];
    let mut shifts: Vec<[f64; D]> = Vec::with_capacity(27);
    for i in 0..n {
        let x = p.x[i];
        // the periodic images that may lie within a radius of the domain
        shifts.clear();
        shifts.push([0.0; D]);
        for k in 0..D {
            let Some((lo, hi)) = periodic[k] else {
                continue;
            };
            let l = hi - lo;
            let base = shifts.len();
            for (near, s) in [(x[k] < lo + radius, l), (x[k] >= hi - radius, -l)] {
                if !near {
                    continue;
                }
                for j in 0..base {
                    let mut v = shifts[j];
                    v[k] = s;
                    shifts.push(v);
                }
            }
        }
        for (si, sv) in shifts.iter().enumerate() {
            if si == 0 && decomp.is_interior(me, &x, radius, &periodic) {
                continue;
            }
            let xs: [f64; D] = std::array::from_fn(|k| x[k] + sv[k]);
            for r in 0..comm.size() {
                if (si == 0 && r == me) || !decomp.is_near(r, &xs, radius, &periodic) {
                    continue;
                }
                if r == me {
                    p.push_halo(i, *sv);
                } else {
                    send[r].push((i as u32, *sv));
                }
            }
        }
    }
    let bytes: Vec<Vec<u8>> = send
        .iter()
        .map(|list| {
            let mut e = Encoder::default();
            for &(i, s) in list {
                let i = i as usize;
                p.put_halo_fields(i, &s, &mut e);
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
            let r = p.push_ghost(&mut d);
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
/// [`super::refresh_halo`]).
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
                        let x: [f64; D] = std::array::from_fn(|k| p.x[i][k] + s[k]);
                        put_vec(&mut e, &x);
                        put_vec(&mut e, &p.v[i]);
                        e.u8(p.kind[i]);
                        e.f64(p.hs[i]);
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
                        e.f64(p.p_own.get(i).copied().unwrap_or(0.0));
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
                        p.hs[g] = d.f64()?;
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
                        let po = d.f64()?;
                        if let Some(s) = p.p_own.get_mut(g) {
                            *s = po;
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
