//! Particle storage in structure-of-arrays form.
//!
//! Every per-particle quantity is its own `Vec`. The first `n_owned` entries
//! are the particles this process owns and integrates; they are followed by
//! *halo* copies (periodic images now, MPI neighbours later), each of which
//! records the owned particle it copies (`halo_src`), the axes it is
//! mirrored along (`halo_flip`, symmetry planes) and the shift added to its
//! position (`halo_shift`). Passes that read neighbours run after a
//! [`crate::parallel::refresh_halo`] of the fields they read.
//!
//! The fields are declared once, in the `particle_fields!` list below
//! (see [`fields`]); every operation on whole particles walks that list.

pub mod fields;

use crate::checkpoint::{CheckpointError, Decoder, Encoder};
use fields::{Field, Halo, Make, Value, Visit, VisitMut, VisitPair};

/// Largest number of fluids (phases) a case may have.
pub const MAX_PHASES: usize = 4;

/// `kind` of a fluid particle; wall particles of wall `w` have kind `w + 1`
/// (see [`crate::boundary::walls`]), buffer particles of open boundary `b`
/// kind `BUFFER0 + b` (see [`crate::boundary::open`]).
pub const FLUID: u8 = 0;
/// Kind of the buffer particles of the first open boundary.
pub const BUFFER0: u8 = 128;
/// Largest number of walls a case may have.
pub const MAX_WALLS: usize = BUFFER0 as usize - 1;

/// Whether a kind is a wall (dummy) particle.
#[inline(always)]
pub fn is_wall(kind: u8) -> bool {
    kind != FLUID && kind < BUFFER0
}

/// Bit of a particle's tag that marks a wall particle.
pub const WALL_TAG: i32 = 0x100;
/// Bits of a particle's tag that hold its phase.
pub const PHASE_TAG: i32 = 0xff;

/// Each particle's phase | [`WALL_TAG`] for walls, as i32 for gathering
/// (a wall particle's phase is clamped below [`MAX_PHASES`]: it is
/// gathered, then masked).
pub fn particle_tags(kind: &[u8], phase: &[u8]) -> Vec<i32> {
    tags(kind, phase, is_wall)
}

/// Each particle's phase | [`WALL_TAG`] for every particle that is not
/// fluid (walls and the buffers of open boundaries), for the lane loops
/// that sum over fluid neighbours only (the phase clamped as in
/// [`particle_tags`]).
pub fn fluid_tags(kind: &[u8], phase: &[u8]) -> Vec<i32> {
    tags(kind, phase, |k| k != FLUID)
}

/// Phase (clamped below [`MAX_PHASES`]) | [`WALL_TAG`] where `marked(kind)`.
fn tags(kind: &[u8], phase: &[u8], marked: fn(u8) -> bool) -> Vec<i32> {
    use rayon::prelude::*;
    kind.par_iter()
        .zip(phase.par_iter())
        .map(|(&k, &ph)| {
            (ph as i32).min(MAX_PHASES as i32 - 1) | if marked(k) { WALL_TAG } else { 0 }
        })
        .collect()
}

/// Whether a kind is a buffer particle of an inlet or outlet.
#[inline(always)]
pub fn is_buffer(kind: u8) -> bool {
    kind >= BUFFER0
}

/// `halo_src` of a ghost received from another rank.
pub const REMOTE: u32 = u32::MAX;

/// Who gets which owned particles, and where the received ghosts are (the
/// MPI halo, see [`crate::parallel::ghosts`]; empty in a serial run).
#[derive(Clone, Debug, Default)]
pub struct GhostPlan<const D: usize> {
    /// Per destination rank: (owned index, periodic shift) of each ghost sent.
    pub send: Vec<Vec<(u32, [f64; D])>>,
    /// Per source rank: (first entry, count) of its ghosts in this rank's
    /// arrays.
    pub recv: Vec<(usize, usize)>,
}

impl<const D: usize> GhostPlan<D> {
    pub fn is_active(&self) -> bool {
        !self.send.is_empty()
    }
}

/// Which fields a halo refresh copies from the owned originals.
#[derive(Clone, Copy, Debug)]
pub enum HaloFields {
    /// Positions (source + shift), velocities and smoothing-length factors.
    Kinematics,
    /// Density, volume and pressure (after the density pass).
    Thermo,
    /// Interface normals (after the normal pass).
    Normals,
    /// Extrapolated pressure and velocity of wall particles (after the wall
    /// pass).
    Wall,
}

/// Declares the particle fields once: `name: type, layout, halo, default;`
/// with layout `particle` (one value each) or `fluid` (`nphase` values
/// each) and the [`Halo`] kind. Generates the struct and the visitors that
/// every whole-set operation (sort, halo, ghosts, subset, checkpoint) uses.
/// The order is the checkpoint's.
macro_rules! particle_fields {
    ($( $(#[$doc:meta])* $name:ident : $ty:ty, $layout:ident, $halo:ident, $default:expr $(, since $since:literal)?; )*) => {
        #[derive(Clone, Debug, Default)]
        pub struct Particles<const D: usize> {
            /// Number of owned particles; entries beyond are halo copies.
            pub n_owned: usize,
            /// Number of phases; the per-fluid fields hold `nphase` entries
            /// per particle (flat, index `i * nphase + k`).
            pub nphase: usize,
            $( $(#[$doc])* pub $name: Vec<$ty>, )*
            /// Fluid particles next to another fluid: the Shepard mean
            /// pressure of their own fluid in their support (see
            /// [`crate::physics::pressure`]); scratch of each evaluation,
            /// written before the force pass, empty when unused.
            pub p_own: Vec<f64>,
            pub halo_src: Vec<u32>,
            pub halo_shift: Vec<[f64; D]>,
            /// Bit k set: the halo copy is mirrored along axis k (a symmetry plane),
            /// `x_g[k] = −x_s[k] + shift[k]`, and its velocity and normals have
            /// component k reversed.
            pub halo_flip: Vec<u8>,
            /// Ghosts exchanged with other ranks (empty in a serial run), see
            /// [`crate::parallel::ghosts`]; their `halo_src` is
            /// [`REMOTE`].
            pub ghosts: GhostPlan<D>,
        }

        impl<const D: usize> Particles<D> {
            /// Reads every registered field.
            pub fn visit<V: Visit<D>>(&self, v: &mut V) {
                $( v.field(&particle_fields!(@meta $name, $layout, $halo $(, $since)?), &self.$name); )*
            }
            /// Changes every registered field.
            pub fn visit_mut<V: VisitMut<D>>(&mut self, v: &mut V) {
                $( v.field(&particle_fields!(@meta $name, $layout, $halo $(, $since)?), &mut self.$name); )*
            }
            /// Changes every registered field from the same field of `o`.
            pub fn visit_pair<V: VisitPair<D>>(&mut self, o: &Self, v: &mut V) {
                $( v.field(&particle_fields!(@meta $name, $layout, $halo $(, $since)?), &mut self.$name, &o.$name); )*
            }
            /// An owned-only set (no halo) whose fields `v` makes from ours.
            pub fn make<V: Make<D>>(&self, n_owned: usize, nphase: usize, v: &mut V) -> Self {
                Particles {
                    n_owned,
                    nphase,
                    $( $name: v.field(&particle_fields!(@meta $name, $layout, $halo $(, $since)?), &self.$name), )*
                    p_own: Vec::new(),
                    halo_src: Vec::new(),
                    halo_shift: Vec::new(),
                    halo_flip: Vec::new(),
                    ghosts: Default::default(),
                }
            }
            /// Sets every field added after format `version` to its
            /// default (a set read from an older checkpoint).
            fn fill_newer_than(&mut self, version: u32) {
                $( let f = particle_fields!(@meta $name, $layout, $halo $(, $since)?);
                if f.since > version {
                    self.$name = vec![$default; self.n_owned * f.per(self.nphase)];
                } )*
            }
            /// Appends one owned particle with every field at its default.
            fn push_defaults(&mut self) {
                $( for _ in 0..particle_fields!(@meta $name, $layout, $halo $(, $since)?).per(self.nphase) {
                    self.$name.push($default);
                } )*
                self.n_owned += 1;
            }
        }
    };
    (@meta $name:ident, $layout:ident, $halo:ident) => {
        particle_fields!(@meta $name, $layout, $halo, 1)
    };
    (@meta $name:ident, particle, $halo:ident, $since:literal) => {
        Field { name: stringify!($name), per_fluid: false, halo: Halo::$halo, since: $since }
    };
    (@meta $name:ident, fluid, $halo:ident, $since:literal) => {
        Field { name: stringify!($name), per_fluid: true, halo: Halo::$halo, since: $since }
    };
}

particle_fields! {
    x: [f64; D], particle, Position, [0.0; D];
    v: [f64; D], particle, Mirrored, [0.0; D];
    /// Acceleration of the last force evaluation (owned entries only).
    a: [f64; D], particle, Copied, [0.0; D];
    m: f64, particle, Copied, 0.0;
    rho: f64, particle, Copied, 0.0;
    /// Particle volume V = 1/Σ_j W_ij (number-density form of (4)).
    vol: f64, particle, Copied, 0.0;
    p: f64, particle, Copied, 0.0;
    phase: u8, particle, Copied, 0;
    /// [`FLUID`] or `1 + wall index` for a wall (dummy) particle. Wall
    /// particles are owned and listed like fluid ones but never integrated;
    /// their `p` and `v` hold the values extrapolated from the fluid.
    kind: u8, particle, Copied, FLUID;
    /// Stable particle identifier, carried through sorting.
    id: u32, particle, Copied, 0;
    /// Unit colour-gradient normal (9) from this particle's phase towards
    /// phase k; zero for the own phase and where the normal is unreliable.
    normal: [f64; D], fluid, Mirrored, [0.0; D];
    /// |n| of the colour gradient (9) towards phase k (an approximation of
    /// the interface delta function); zero where unreliable.
    nmag: f64, fluid, Copied, 0.0;
    /// Σ_{j∈k} V_j W_ij: the smoothed colour of phase k at the particle
    /// (gives its distance to the interface, see `physics::surface`).
    cfrac: f64, fluid, Copied, 0.0;
    /// Wall particles: the pressure extrapolated from the fluid of each
    /// phase k alone (`i * nphase + k`), which a fluid particle of phase k
    /// sees (see [`crate::boundary::walls`]); unused for fluid particles.
    pwall: f64, fluid, Copied, 0.0;
    /// Curvature of the particle's strongest interface (for output).
    curv: f64, particle, Copied, 0.0;
    /// Index of the strongest interface's other phase (for output), or 255.
    dominant: u8, particle, Copied, 255;
    /// Gradient of the particle concentration, Σ_j V_j ∇W_ij, of the last
    /// force pass (owned entries only; drives particle shifting).
    grad_c: [f64; D], particle, Owned, [0.0; D];
    /// Unit direction towards other phases within the support (zero in the
    /// bulk) of the last force pass (owned entries only; shifting removes
    /// the shift's component along it).
    iface_dir: [f64; D], particle, Owned, [0.0; D];
    /// Resolution level: spacing, smoothing length and lattice volume are
    /// the case's times 2^level (see [`crate::physics::levels`]).
    level: u8, particle, Copied, 0, since 4;
    /// Smoothing length over the case's, `h_i / h` (1 with one level; see
    /// [`crate::physics::levels`]).
    hs: f64, particle, Copied, 1.0, since 4;
    /// Unit normal of the nearest edge between resolution levels within
    /// reach (zero elsewhere; owned entries only): shifting removes the
    /// shift's component along it (see [`crate::refine`]).
    level_dir: [f64; D], particle, Owned, [0.0; D], since 4;
}

impl<const D: usize> Particles<D> {
    /// Builds an owned-only particle set (the other fields at their
    /// defaults, V = m/ρ, ids 0, 1, …).
    pub fn new(
        nphase: usize,
        x: Vec<[f64; D]>,
        v: Vec<[f64; D]>,
        m: Vec<f64>,
        rho: Vec<f64>,
        phase: Vec<u8>,
    ) -> Self {
        let n = x.len();
        assert!(v.len() == n && m.len() == n && rho.len() == n && phase.len() == n);
        assert!((1..=MAX_PHASES).contains(&nphase));
        let mut p = Particles {
            nphase,
            ..Default::default()
        };
        for _ in 0..n {
            p.push_defaults();
        }
        p.vol = m.iter().zip(&rho).map(|(m, r)| m / r).collect();
        p.id = (0..n as u32).collect();
        (p.x, p.v, p.m, p.rho, p.phase) = (x, v, m, rho, phase);
        p
    }

    /// Whether entry `i` is a fluid particle.
    #[inline(always)]
    pub fn is_fluid(&self, i: usize) -> bool {
        self.kind[i] == FLUID
    }

    /// Number of owned fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.kind[..self.n_owned]
            .iter()
            .filter(|&&k| k == FLUID)
            .count()
    }

    /// Keeps the owned particles for which `keep(i)` is true, in order
    /// (halo entries must have been cleared).
    pub fn retain_owned(&mut self, keep: &[bool]) {
        debug_assert!(self.halo_src.is_empty() && keep.len() == self.n_owned);
        let order: Vec<u32> = (0..self.n_owned as u32)
            .filter(|&i| keep[i as usize])
            .collect();
        self.permute_owned(&order);
        self.n_owned = order.len();
    }

    /// Appends an owned particle (halo entries must have been cleared);
    /// the fields not given start at their defaults.
    #[allow(clippy::too_many_arguments)]
    pub fn push_owned(
        &mut self,
        x: [f64; D],
        v: [f64; D],
        m: f64,
        rho: f64,
        phase: u8,
        kind: u8,
        id: u32,
    ) {
        debug_assert!(self.halo_src.is_empty());
        let i = self.n_owned;
        self.push_defaults();
        (self.x[i], self.v[i], self.m[i], self.rho[i]) = (x, v, m, rho);
        self.vol[i] = m / rho;
        (self.phase[i], self.kind[i], self.id[i]) = (phase, kind, id);
    }

    /// Total number of entries (owned + halo).
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Drops all halo entries.
    pub fn clear_halo(&mut self) {
        struct Truncate(usize, usize);
        impl<const D: usize> VisitMut<D> for Truncate {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>) {
                if f.halo != Halo::Owned {
                    v.truncate(self.0 * f.per(self.1));
                }
            }
        }
        self.visit_mut(&mut Truncate(self.n_owned, self.nphase));
        self.halo_src.clear();
        self.halo_shift.clear();
        self.halo_flip.clear();
        self.ghosts = Default::default();
    }

    /// Appends a ghost received from another rank (see
    /// [`crate::parallel::ghosts`]): every field a halo copy holds, read in
    /// the order [`Self::put_halo_fields`] wrote them.
    pub fn push_ghost(&mut self, d: &mut Decoder) -> Result<(), CheckpointError> {
        struct Read<'a, 'b>(&'a mut Decoder<'b>, usize, Result<(), CheckpointError>);
        impl<const D: usize> VisitMut<D> for Read<'_, '_> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>) {
                if f.halo == Halo::Owned || self.2.is_err() {
                    return;
                }
                for _ in 0..f.per(self.1) {
                    match T::get(self.0) {
                        Ok(x) => v.push(x),
                        Err(e) => {
                            self.2 = Err(e);
                            return;
                        }
                    }
                }
            }
        }
        let mut r = Read(d, self.nphase, Ok(()));
        self.visit_mut(&mut r);
        r.2?;
        self.halo_src.push(REMOTE);
        self.halo_shift.push([0.0; D]);
        self.halo_flip.push(0);
        Ok(())
    }

    /// Writes every field a halo copy holds of owned particle `i`, its
    /// position shifted by `shift` (for [`Self::push_ghost`] on another
    /// rank).
    pub fn put_halo_fields(&self, i: usize, shift: &[f64; D], e: &mut Encoder) {
        struct Write<'a, const D: usize>(&'a mut Encoder, usize, usize, [f64; D]);
        impl<const D: usize> Visit<D> for Write<'_, D> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &[T]) {
                if f.halo == Halo::Owned {
                    return;
                }
                let per = f.per(self.2);
                for k in 0..per {
                    match f.halo {
                        Halo::Owned => unreachable!(),
                        Halo::Position => v[self.1 * per + k].shifted(&self.3).put(self.0),
                        _ => v[self.1 * per + k].put(self.0),
                    }
                }
            }
        }
        self.visit(&mut Write(e, i, self.nphase, *shift));
    }

    /// The owned particles `idx`, as an owned-only set.
    pub fn subset(&self, idx: &[u32]) -> Particles<D> {
        self.make(idx.len(), self.nphase, &mut Pick(idx, self.nphase))
    }

    /// Appends the owned particles of `o` (halo entries of both cleared).
    pub fn append_owned(&mut self, o: Particles<D>) {
        debug_assert!(self.halo_src.is_empty() && o.nphase == self.nphase);
        struct Extend(usize, usize);
        impl<const D: usize> VisitPair<D> for Extend {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>, o: &[T]) {
                v.extend_from_slice(&o[..self.0 * f.per(self.1)]);
            }
        }
        self.visit_pair(&o, &mut Extend(o.n_owned, self.nphase));
        self.n_owned += o.n_owned;
    }

    /// Appends a halo copy of owned particle `src` shifted by `shift`.
    pub fn push_halo(&mut self, src: usize, shift: [f64; D]) {
        self.push_halo_mirrored(src, shift, 0);
    }

    /// Appends a halo copy of owned particle `src`, mirrored along the axes
    /// in `mask` and then shifted by `shift`.
    pub fn push_halo_mirrored(&mut self, src: usize, shift: [f64; D], mask: u8) {
        struct Mirror<const D: usize>(usize, usize, [f64; D], u8);
        impl<const D: usize> VisitMut<D> for Mirror<D> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>) {
                if f.halo == Halo::Owned {
                    // (src may itself be a halo entry, e.g. a ghost's image)
                    return;
                }
                let per = f.per(self.1);
                for k in 0..per {
                    let s = v[self.0 * per + k];
                    v.push(match f.halo {
                        Halo::Owned => unreachable!(),
                        Halo::Position => s.mirrored(self.3).shifted(&self.2),
                        Halo::Mirrored => s.mirrored(self.3),
                        Halo::Copied => s,
                    });
                }
            }
        }
        self.visit_mut(&mut Mirror(src, self.nphase, shift, mask));
        self.halo_src.push(src as u32);
        self.halo_shift.push(shift);
        self.halo_flip.push(mask);
    }

    /// Copies the given fields from the owned originals to their local halo
    /// copies (periodic and mirror images; the MPI ghosts are refreshed by
    /// [`crate::parallel::refresh_halo`], which calls this).
    pub fn refresh_local_halo(&mut self, fields: HaloFields) {
        let n = self.n_owned;
        for (k, &s) in self.halo_src.iter().enumerate() {
            if s == REMOTE {
                continue;
            }
            let s = s as usize;
            let g = n + k;
            let mask = self.halo_flip[k];
            match fields {
                HaloFields::Kinematics => {
                    self.x[g] = self.x[s].mirrored(mask).shifted(&self.halo_shift[k]);
                    self.v[g] = self.v[s].mirrored(mask);
                    self.hs[g] = self.hs[s];
                }
                HaloFields::Thermo => {
                    self.rho[g] = self.rho[s];
                    self.vol[g] = self.vol[s];
                    self.p[g] = self.p[s];
                }
                HaloFields::Wall => {
                    if self.kind[s] != FLUID {
                        self.p[g] = self.p[s];
                        self.v[g] = self.v[s].mirrored(mask);
                        let np = self.nphase;
                        for q in 0..np {
                            self.cfrac[g * np + q] = self.cfrac[s * np + q];
                            self.pwall[g * np + q] = self.pwall[s * np + q];
                        }
                    }
                }
                HaloFields::Normals => {
                    let np = self.nphase;
                    for q in 0..np {
                        self.normal[g * np + q] = self.normal[s * np + q].mirrored(mask);
                        self.nmag[g * np + q] = self.nmag[s * np + q];
                    }
                    if !self.p_own.is_empty() {
                        self.p_own[g] = self.p_own[s];
                    }
                }
            }
        }
    }

    /// Reorders the owned particles by `order` (a permutation of 0..n_owned,
    /// or a selection of them). Halo entries must have been cleared.
    pub fn permute_owned(&mut self, order: &[u32]) {
        debug_assert!(self.halo_src.is_empty());
        struct Perm<'a>(&'a [u32], usize);
        impl<const D: usize> VisitMut<D> for Perm<'_> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>) {
                *v = Pick(self.0, self.1).field(f, v.as_slice());
            }
        }
        self.visit_mut(&mut Perm(order, self.nphase));
    }
}

/// The entries of particles `idx` of a field, in that order.
struct Pick<'a>(&'a [u32], usize);

impl<const D: usize> Make<D> for Pick<'_> {
    fn field<T: Value<D>>(&mut self, f: &Field, old: &[T]) -> Vec<T> {
        let per = f.per(self.1);
        if per == 1 {
            self.0.iter().map(|&i| old[i as usize]).collect()
        } else {
            self.0
                .iter()
                .flat_map(|&i| (0..per).map(move |k| old[i as usize * per + k]))
                .collect()
        }
    }
}

impl<const D: usize> Particles<D> {
    /// Writes every owned field (halo entries are rebuilt on reading).
    pub fn save_owned(&self, e: &mut Encoder) {
        struct Save<'a>(&'a mut Encoder, usize, usize);
        impl<const D: usize> Visit<D> for Save<'_> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &[T]) {
                T::put_all(&v[..self.1 * f.per(self.2)], self.0);
            }
        }
        let n = self.n_owned;
        let np = self.nphase;
        e.tag("particles");
        e.u64(n as u64);
        e.u64(np as u64);
        self.visit(&mut Save(e, n, np));
    }

    /// Reads what [`save_owned`](Self::save_owned) wrote: an owned-only set.
    pub fn load_owned(d: &mut Decoder) -> Result<Self, CheckpointError> {
        struct Load<'a, 'b>(&'a mut Decoder<'b>, Result<(), CheckpointError>);
        impl<const D: usize> Make<D> for Load<'_, '_> {
            fn field<T: Value<D>>(&mut self, f: &Field, _: &[T]) -> Vec<T> {
                if self.1.is_err() || f.since > self.0.version {
                    return Vec::new();
                }
                T::get_all(self.0).unwrap_or_else(|e| {
                    self.1 = Err(e);
                    Vec::new()
                })
            }
        }
        struct Lengths(usize, usize, Option<&'static str>);
        impl<const D: usize> Visit<D> for Lengths {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &[T]) {
                if v.len() != self.0 * f.per(self.1) && self.2.is_none() {
                    self.2 = Some(f.name);
                }
            }
        }
        d.tag("particles")?;
        let n = d.u64()? as usize;
        let np = d.u64()? as usize;
        if !(1..=MAX_PHASES).contains(&np) {
            return Err(CheckpointError::Payload(format!("{np} fluids")));
        }
        let mut load = Load(d, Ok(()));
        let version = load.0.version;
        let mut p = Particles::<D>::default().make(n, np, &mut load);
        load.1?;
        p.fill_newer_than(version);
        let mut len = Lengths(n, np, None);
        p.visit(&mut len);
        if let Some(name) = len.2 {
            return Err(CheckpointError::Payload(format!(
                "the particle field {name} has the wrong length"
            )));
        }
        if p.phase.iter().any(|&q| q as usize >= np) {
            return Err(CheckpointError::Payload(
                "a particle's phase is beyond the fluids".into(),
            ));
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A set written in format 3 (before the resolution levels) reads with
    /// every later field at its default, the others unchanged.
    #[test]
    fn reads_a_version_3_set() {
        let mut p = Particles::<2>::new(
            2,
            vec![[0.1, 0.2], [0.3, 0.4]],
            vec![[1.0, 0.0], [0.0, -1.0]],
            vec![0.5, 0.25],
            vec![1.0, 2.0],
            vec![0, 1],
        );
        p.level = vec![1, 1];
        p.hs = vec![2.0, 1.5];
        // what a version-3 build wrote: the fields since 1 only
        struct Old<'a>(&'a mut Encoder);
        impl<const D: usize> Visit<D> for Old<'_> {
            fn field<T: Value<D>>(&mut self, f: &Field, v: &[T]) {
                if f.since <= 3 {
                    T::put_all(v, self.0);
                }
            }
        }
        let mut e = Encoder::default();
        e.tag("particles");
        e.u64(2);
        e.u64(2);
        p.visit(&mut Old(&mut e));
        let mut d = Decoder::of_version(&e.buf, 3);
        let q = Particles::<2>::load_owned(&mut d).unwrap();
        assert!(d.is_done());
        assert_eq!((&q.x, &q.m, &q.phase), (&p.x, &p.m, &p.phase));
        assert_eq!((q.level, q.hs), (vec![0, 0], vec![1.0, 1.0]));
        assert_eq!(q.level_dir, vec![[0.0; 2]; 2]);
        // and the current format round-trips every field
        let mut e = Encoder::default();
        p.level = vec![1, 0];
        p.save_owned(&mut e);
        let s = Particles::<2>::load_owned(&mut Decoder::new(&e.buf)).unwrap();
        assert_eq!((s.level, s.hs), (vec![1, 0], vec![2.0, 1.5]));
    }
}
