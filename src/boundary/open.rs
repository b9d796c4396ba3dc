//! Permeable boundaries: an inlet buffer zone with imposed velocity and an
//! outlet buffer zone with imposed pressure, controlled by markers on the
//! boundary surface (the paper's "Boundary Conditions", after Braun et al.).
//!
//! **Buffer zones.** Behind an open face of the domain lies a zone
//! `L = (⌈2h/dx⌉ + 1) dx` deep (one support plus one layer of slack) of
//! *buffer particles*. They take part in every sum of the fluid particles,
//! so the fluid next to the boundary sees a complete support, but they are
//! not integrated: their values are imposed.
//!
//! **Markers.** On the boundary surface sits a lattice of markers (spacing
//! dx along the face). Each step every marker takes the Shepard average of
//! the fluid particles within one support of it, `φ_m = Σ_f φ_f W_mf /
//! Σ_f W_mf`; markers do not take part in the approximation. A buffer
//! particle reads the marker at its place on the face:
//!
//! * inlet: velocity imposed (`u_in`, raised smoothly from zero over
//!   `ramp_time`, switchable at `change_time`: the sudden load; uniform, or
//!   with `profile = "parabolic"` the laminar profile between the walls
//!   across the face, `u_in` its peak), pressure from the marker (zero
//!   normal gradient);
//! * outlet: pressure imposed (`p_out`), velocity from the marker (zero
//!   normal gradient), except that its normal component is clipped to
//!   outflow: where the fluid at the face runs back into the domain (a
//!   vortex or a wake passing the outlet) the buffer takes zero normal
//!   velocity, like the "inletOutlet" condition of finite-volume codes.
//!   Copying the backflow let the buffer feed a jet into the domain; in
//!   `walls::vortex_through_outlet` (swirl 3 U) 87 % of the vortex's
//!   perturbation energy stayed in the domain, against 0.6 % now.
//!
//! The buffer particle's density follows from its pressure by its fluid's
//! Tait law, its volume from its mass.
//!
//! **Creating and removing particles.** Inlet buffer particles move at
//! `u_in`; one that crosses the face becomes a fluid particle, and a new
//! buffer particle is queued at its position shifted back by `L` (so the
//! buffer lattice repeats and the inflow is exactly `ρ u_in A`). A fluid
//! particle that crosses an outlet face becomes an outlet buffer particle
//! of *its own fluid* (a liquid is never turned into air) and moves on at
//! the normal component of the marker velocity (along the face it keeps
//! its place, so the zone stays filled next to walls and jets; drifting it
//! along the face too stopped the vortex case at the outlet once inflow
//! was allowed); it is removed when it leaves the zone's far end,
//! and counted per fluid. Creation and removal change the particle arrays,
//! so they wait for the next neighbour rebuild; the extra layer of slack
//! covers the travel between rebuilds (at most half the skin, 0.3 dx).
//! A fluid particle that flows back into an inlet zone is mirrored back
//! and counted (`inlet_backflow`).
//!
//! The mass that crossed each face (`mass_in`, `mass_out`) and the particles
//! created and removed are kept in [`OpenStats`] for history.csv.

use crate::kernel::Kernel;
use crate::particles::{BUFFER0, FLUID, MAX_PHASES, Particles};
use crate::physics::Model;

/// Inlet or outlet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenKind {
    Inlet,
    Outlet,
}

/// One open boundary of a case.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenSpec<const D: usize> {
    pub name: String,
    pub kind: OpenKind,
    /// The face: axis and side (upper = the domain's hi face).
    pub axis: usize,
    pub upper: bool,
    /// Coordinate of the face.
    pub plane: f64,
    /// Depth L of the buffer zone.
    pub depth: f64,
    /// Inlet: the fluid that flows in, its velocity and its change.
    pub fluid: u8,
    pub velocity: [f64; D],
    pub change: Option<(f64, [f64; D])>,
    /// Inlet: the axes across which the inflow is parabolic, each with the
    /// walls' coordinates, `u(x) = u_in Π 4 s (1 − s)`, `s = (x_k − lo)/(hi
    /// − lo)` (empty: uniform).
    pub profile: Vec<(usize, f64, f64)>,
    /// Inlet: the inflow rises as `(1 − cos(π t/ramp))/2` up to `ramp`
    /// (0: none).
    pub ramp: f64,
    /// Outlet: the imposed pressure (absolute, background included).
    pub pressure: f64,
    /// Mass of a created particle (inlet).
    pub mass: f64,
    /// Lattice of the markers on the face: origin, spacing and count along
    /// each axis (the face's own axis has count 1).
    pub marker_lo: [f64; D],
    pub marker_dx: [f64; D],
    pub marker_n: [usize; D],
    /// The resolution level of the face's particles (the coarsest; 0
    /// without levels) and its h factor.
    pub level: u8,
    pub h_scale: f64,
}

impl<const D: usize> OpenSpec<D> {
    /// +1 when the domain lies at larger coordinates than the face.
    pub fn inward(&self) -> f64 {
        if self.upper { -1.0 } else { 1.0 }
    }

    /// Signed distance into the domain (negative inside the buffer zone).
    #[inline]
    pub fn depth_of(&self, x: &[f64; D]) -> f64 {
        self.inward() * (x[self.axis] - self.plane)
    }

    /// The inflow velocity at time `t` and place `x`.
    pub fn velocity_at(&self, t: f64, x: &[f64; D]) -> [f64; D] {
        let v = match self.change {
            Some((tc, v)) if t >= tc => v,
            _ if t < self.ramp => {
                let s = 0.5 * (1.0 - (std::f64::consts::PI * t / self.ramp).cos());
                self.velocity.map(|u| s * u)
            }
            _ => self.velocity,
        };
        if self.profile.is_empty() {
            return v;
        }
        let f: f64 = self
            .profile
            .iter()
            .map(|&(k, lo, hi)| {
                let s = ((x[k] - lo) / (hi - lo)).clamp(0.0, 1.0);
                4.0 * s * (1.0 - s)
            })
            .product();
        v.map(|u| f * u)
    }

    fn n_markers(&self) -> usize {
        self.marker_n.iter().product()
    }

    /// Index of the marker nearest to `x` along the face.
    fn marker_of(&self, x: &[f64; D]) -> usize {
        let mut idx = 0;
        for k in 0..D {
            let c = if k == self.axis {
                0
            } else {
                let f = ((x[k] - self.marker_lo[k]) / self.marker_dx[k]).floor();
                (f.max(0.0) as usize).min(self.marker_n[k] - 1)
            };
            idx = idx * self.marker_n[k] + c;
        }
        idx
    }

    fn marker_pos(&self, mut idx: usize) -> [f64; D] {
        let mut x = [0.0; D];
        for k in (0..D).rev() {
            let c = idx % self.marker_n[k];
            idx /= self.marker_n[k];
            x[k] = if k == self.axis {
                self.plane
            } else {
                self.marker_lo[k] + (c as f64 + 0.5) * self.marker_dx[k]
            };
        }
        x
    }
}

/// Counters of what crossed the open boundaries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OpenStats {
    /// Mass that entered through inlets [kg] (per unit depth in 2D).
    pub mass_in: f64,
    /// Net mass that left through outlets.
    pub mass_out: f64,
    pub created: u64,
    pub removed: u64,
    /// Particles removed at outlets, per fluid.
    pub removed_per_fluid: [u64; MAX_PHASES],
    /// Fluid particles that flowed back into an inlet zone (mirrored back).
    pub inlet_backflow: u64,
}

/// All open boundaries of a case, with the creation queue and counters.
#[derive(Clone, Debug, Default)]
pub struct OpenBoundaries<const D: usize> {
    pub specs: Vec<OpenSpec<D>>,
    /// Inlet particles waiting for the next rebuild: (boundary, position).
    pending: Vec<(usize, [f64; D])>,
    pub stats: OpenStats,
    /// Next particle id to hand out.
    pub next_id: u32,
    /// Marker values of the last pass, per boundary: (Σ W, Σ p W, Σ v W).
    markers: Vec<Vec<(f64, f64, [f64; D])>>,
}

impl<const D: usize> OpenBoundaries<D> {
    pub fn new(specs: Vec<OpenSpec<D>>, next_id: u32) -> Self {
        let markers = specs
            .iter()
            .map(|s| vec![(0.0, 0.0, [0.0; D]); s.n_markers()])
            .collect();
        OpenBoundaries {
            specs,
            pending: Vec::new(),
            stats: OpenStats::default(),
            next_id,
            markers,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Whether particles wait to be created or removed.
    pub fn has_pending(&self, p: &Particles<D>) -> bool {
        !self.pending.is_empty() || self.removable(p).is_some()
    }

    fn removable(&self, p: &Particles<D>) -> Option<usize> {
        (0..p.n_owned).find(|&i| {
            let k = p.kind[i];
            k >= BUFFER0 && {
                let s = &self.specs[(k - BUFFER0) as usize];
                s.kind == OpenKind::Outlet && s.depth_of(&p.x[i]) < -s.depth
            }
        })
    }

    /// After the fluid's drift: the buffer particles move (inlet ones at
    /// their velocity, outlet ones along the face normal only), particles
    /// that crossed a face change kind (inlet buffer → fluid, fluid →
    /// outlet buffer), backflow into an inlet is mirrored, and the creation
    /// queue moves with the inflow.
    pub fn transfer(&mut self, p: &mut Particles<D>, t: f64, dt: f64) {
        if self.specs.is_empty() {
            return;
        }
        for i in 0..p.n_owned {
            let kind = p.kind[i];
            if kind < BUFFER0 {
                continue;
            }
            let s = &self.specs[(kind - BUFFER0) as usize];
            match s.kind {
                OpenKind::Inlet => {
                    for k in 0..D {
                        p.x[i][k] += dt * p.v[i][k];
                    }
                }
                OpenKind::Outlet => p.x[i][s.axis] += dt * p.v[i][s.axis],
            }
        }
        for (b, x) in self.pending.iter_mut() {
            let v = self.specs[*b].velocity_at(t, x);
            for k in 0..D {
                x[k] += v[k] * dt;
            }
        }
        for i in 0..p.n_owned {
            let kind = p.kind[i];
            if kind >= BUFFER0 {
                let b = (kind - BUFFER0) as usize;
                let s = &self.specs[b];
                if s.depth_of(&p.x[i]) >= 0.0 {
                    p.kind[i] = FLUID;
                    match s.kind {
                        OpenKind::Inlet => {
                            self.stats.mass_in += p.m[i];
                            let mut x = p.x[i];
                            x[s.axis] -= s.inward() * s.depth;
                            self.pending.push((b, x));
                        }
                        OpenKind::Outlet => self.stats.mass_out -= p.m[i],
                    }
                }
            } else if kind == FLUID {
                for (b, s) in self.specs.iter().enumerate() {
                    let d = s.depth_of(&p.x[i]);
                    if d >= 0.0 {
                        continue;
                    }
                    match s.kind {
                        OpenKind::Outlet => {
                            p.kind[i] = BUFFER0 + b as u8;
                            self.stats.mass_out += p.m[i];
                        }
                        OpenKind::Inlet => {
                            p.x[i][s.axis] = 2.0 * s.plane - p.x[i][s.axis];
                            let vin = s.velocity_at(t, &p.x[i])[s.axis];
                            p.v[i][s.axis] = 2.0 * vin - p.v[i][s.axis];
                            self.stats.inlet_backflow += 1;
                        }
                    }
                    break;
                }
            }
        }
    }

    /// Creates the queued inlet particles and removes outlet particles past
    /// the far end of their zone. The halo must have been cleared.
    pub fn apply_pending(&mut self, p: &mut Particles<D>, model: &Model, t: f64) {
        if self.specs.is_empty() {
            return;
        }
        if self.removable(p).is_some() {
            let keep: Vec<bool> = (0..p.n_owned)
                .map(|i| {
                    let k = p.kind[i];
                    if k < BUFFER0 {
                        return true;
                    }
                    let s = &self.specs[(k - BUFFER0) as usize];
                    let gone = s.kind == OpenKind::Outlet && s.depth_of(&p.x[i]) < -s.depth;
                    if gone {
                        self.stats.removed += 1;
                        self.stats.removed_per_fluid[p.phase[i] as usize] += 1;
                    }
                    !gone
                })
                .collect();
            p.retain_owned(&keep);
        }
        // ids: this rank's new particles follow those of the ranks before
        // it, and every rank moves next_id past all of them
        let comm = crate::parallel::world();
        let mut counts = vec![0i64; comm.size()];
        counts[comm.rank()] = self.pending.len() as i64;
        comm.sum_i64(&mut counts);
        let before: i64 = counts[..comm.rank()].iter().sum();
        let total: i64 = counts.iter().sum();
        let after = self.next_id.wrapping_add(total as u32);
        self.next_id = self.next_id.wrapping_add(before as u32);
        for (b, x) in std::mem::take(&mut self.pending) {
            let s = &self.specs[b];
            let rho0 = model.eos[s.fluid as usize].rho0;
            p.push_owned(
                x,
                s.velocity_at(t, &x),
                s.mass,
                rho0,
                s.fluid,
                BUFFER0 + b as u8,
                self.next_id,
            );
            let j = p.n_owned - 1;
            (p.level[j], p.hs[j]) = (s.level, s.h_scale);
            self.next_id = self.next_id.wrapping_add(1);
            self.stats.created += 1;
        }
        self.next_id = after;
    }

    /// The counters summed over all ranks (the history's values).
    pub fn global_stats(&self) -> OpenStats {
        let comm = crate::parallel::world();
        let mut st = self.stats.clone();
        if comm.is_parallel() {
            let mut f = [st.mass_in, st.mass_out];
            comm.sum_f64(&mut f);
            let mut c = vec![
                st.created as i64,
                st.removed as i64,
                st.inlet_backflow as i64,
            ];
            c.extend(st.removed_per_fluid.iter().map(|&r| r as i64));
            comm.sum_i64(&mut c);
            st.mass_in = f[0];
            st.mass_out = f[1];
            st.created = c[0] as u64;
            st.removed = c[1] as u64;
            st.inlet_backflow = c[2] as u64;
            for (k, r) in st.removed_per_fluid.iter_mut().enumerate() {
                *r = c[3 + k] as u64;
            }
        }
        st
    }

    /// The marker pass: Shepard averages of p and v of the fluid near each
    /// face, then the imposed and extrapolated values of every owned buffer
    /// particle. Runs after the density pass.
    pub fn open_pass(&mut self, p: &mut Particles<D>, model: &Model, t: f64) -> bool {
        if self.specs.is_empty() {
            return false;
        }
        for (b, s) in self.specs.iter().enumerate() {
            // the face's level's kernel (the case's without levels)
            let kernel: &Kernel = &model.levels.pair(s.h_scale, s.h_scale);
            let sup = kernel.support;
            let mk = &mut self.markers[b];
            for m in mk.iter_mut() {
                *m = (0.0, 0.0, [0.0; D]);
            }
            // scatter the fluid within one support of the face to the
            // markers (few particles; serial, so deterministic)
            let n_owned = p.n_owned;
            for i in 0..p.len() {
                if p.kind[i] != FLUID {
                    continue;
                }
                // with several ranks each particle counts once: on the rank
                // that owns it (its periodic or mirror copies there too,
                // not a ghost of another rank's particle or its copies)
                if i >= n_owned && p.halo_src[i - n_owned] as usize >= n_owned {
                    continue;
                }
                let d = s.depth_of(&p.x[i]);
                if !(0.0..sup).contains(&d) {
                    continue;
                }
                // markers within one support along the face
                let mut lo = [0usize; D];
                let mut hi = [0usize; D];
                for k in 0..D {
                    if k == s.axis {
                        continue;
                    }
                    let a = ((p.x[i][k] - sup - s.marker_lo[k]) / s.marker_dx[k]).floor();
                    let z = ((p.x[i][k] + sup - s.marker_lo[k]) / s.marker_dx[k]).ceil();
                    lo[k] = a.max(0.0) as usize;
                    hi[k] = (z.max(0.0) as usize).min(s.marker_n[k]);
                }
                let mut c = lo;
                'cells: loop {
                    let mut idx = 0;
                    let mut ok = true;
                    for k in 0..D {
                        if k != s.axis && c[k] >= hi[k] {
                            ok = false;
                        }
                        idx = idx * s.marker_n[k] + if k == s.axis { 0 } else { c[k] };
                    }
                    if ok {
                        let xm = s.marker_pos(idx);
                        let r2: f64 = (0..D).map(|k| (xm[k] - p.x[i][k]).powi(2)).sum();
                        if r2 < kernel.support2 {
                            let w = kernel.w_r2(r2);
                            let e = &mut mk[idx];
                            e.0 += w;
                            e.1 += w * p.p[i];
                            for k in 0..D {
                                e.2[k] += w * p.v[i][k];
                            }
                        }
                    }
                    // next tangential cell
                    let mut k = 0;
                    loop {
                        if k == D {
                            break 'cells;
                        }
                        if k == s.axis {
                            k += 1;
                            continue;
                        }
                        c[k] += 1;
                        if c[k] < hi[k] {
                            break;
                        }
                        c[k] = lo[k];
                        k += 1;
                    }
                }
            }
        }
        // the markers' sums over all ranks
        let comm = crate::parallel::world();
        if comm.is_parallel() {
            let mut flat: Vec<f64> = self
                .markers
                .iter()
                .flatten()
                .flat_map(|(w, pw, vw)| std::iter::once(*w).chain([*pw]).chain(*vw))
                .collect();
            comm.sum_f64(&mut flat);
            let mut it = flat.into_iter();
            for m in self.markers.iter_mut().flatten() {
                m.0 = it.next().unwrap_or(0.0);
                m.1 = it.next().unwrap_or(0.0);
                for k in 0..D {
                    m.2[k] = it.next().unwrap_or(0.0);
                }
            }
        }
        for i in 0..p.n_owned {
            let kind = p.kind[i];
            if kind < BUFFER0 {
                continue;
            }
            let b = (kind - BUFFER0) as usize;
            let s = &self.specs[b];
            let (sw, sp, sv) = self.markers[b][s.marker_of(&p.x[i])];
            let eos = &model.eos[p.phase[i] as usize];
            match s.kind {
                OpenKind::Inlet => {
                    p.v[i] = s.velocity_at(t, &p.x[i]);
                    p.p[i] = if sw > 0.0 {
                        sp / sw
                    } else {
                        model.p_background
                    };
                }
                OpenKind::Outlet => {
                    p.p[i] = s.pressure;
                    if sw > 0.0 {
                        p.v[i] = std::array::from_fn(|k| sv[k] / sw);
                        // no inflow through an outlet
                        if p.v[i][s.axis] * s.inward() > 0.0 {
                            p.v[i][s.axis] = 0.0;
                        }
                    }
                }
            }
            p.rho[i] = eos.density(p.p[i] - model.p_background);
            p.vol[i] = p.m[i] / p.rho[i];
        }
        true
    }
}

impl<const D: usize> OpenBoundaries<D> {
    /// Writes the dynamic state: switch times (an early load moves them),
    /// the creation queue, the counters, the next id and the markers.
    pub fn save_state(&self, e: &mut crate::checkpoint::Encoder) {
        e.tag("open");
        e.u64(self.specs.len() as u64);
        for s in &self.specs {
            e.opt_f64(s.change.map(|c| c.0));
        }
        // the queue and the counters of all ranks (collective)
        let comm = crate::parallel::world();
        let pending: Vec<(usize, [f64; D])> = if comm.is_parallel() {
            let mut q = crate::checkpoint::Encoder::default();
            for (b, x) in &self.pending {
                q.u64(*b as u64);
                q.vecs(std::slice::from_ref(x));
            }
            let mut all = Vec::new();
            for bytes in comm.allgatherv(q.buf) {
                let mut d = crate::checkpoint::Decoder::new(&bytes);
                while !d.is_done() {
                    let b = d.u64().unwrap_or(0) as usize;
                    let x = d.vecs::<D>().ok().and_then(|v| v.first().copied());
                    all.push((b, x.unwrap_or([0.0; D])));
                }
            }
            all
        } else {
            self.pending.clone()
        };
        e.u64(pending.len() as u64);
        for (b, x) in &pending {
            e.u64(*b as u64);
            e.vecs(std::slice::from_ref(x));
        }
        let st = &self.global_stats();
        e.f64(st.mass_in);
        e.f64(st.mass_out);
        e.u64(st.created);
        e.u64(st.removed);
        for r in st.removed_per_fluid {
            e.u64(r);
        }
        e.u64(st.inlet_backflow);
        e.u32(self.next_id);
        for mk in &self.markers {
            e.u64(mk.len() as u64);
            for (sw, sp, sv) in mk {
                e.f64(*sw);
                e.f64(*sp);
                e.vecs(std::slice::from_ref(sv));
            }
        }
    }

    /// Reads what [`save_state`](Self::save_state) wrote into boundaries
    /// built from the same case.
    pub fn load_state(
        &mut self,
        d: &mut crate::checkpoint::Decoder,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        use crate::checkpoint::CheckpointError;
        let one = |d: &mut crate::checkpoint::Decoder| -> Result<[f64; D], CheckpointError> {
            d.vecs::<D>()?
                .first()
                .copied()
                .ok_or_else(|| CheckpointError::Payload("an empty vector".into()))
        };
        d.tag("open")?;
        if d.u64()? != self.specs.len() as u64 {
            return Err(CheckpointError::Payload(
                "the number of open boundaries differs from the case".into(),
            ));
        }
        for s in self.specs.iter_mut() {
            let tc = d.opt_f64()?;
            if let (Some(c), Some(t)) = (s.change.as_mut(), tc) {
                c.0 = t;
            }
        }
        let np = d.len(8)?;
        self.pending.clear();
        for _ in 0..np {
            let b = d.u64()? as usize;
            if b >= self.specs.len() {
                return Err(CheckpointError::Payload(
                    "a queued particle's boundary".into(),
                ));
            }
            self.pending.push((b, one(d)?));
        }
        // with several ranks the queue and the counters live on rank 0
        // (the sums over ranks stay right; queued particles move to their
        // slab at the first rebuild)
        if crate::parallel::world().rank() > 0 {
            self.pending.clear();
        }
        let st = &mut self.stats;
        st.mass_in = d.f64()?;
        st.mass_out = d.f64()?;
        st.created = d.u64()?;
        st.removed = d.u64()?;
        for r in st.removed_per_fluid.iter_mut() {
            *r = d.u64()?;
        }
        st.inlet_backflow = d.u64()?;
        if crate::parallel::world().rank() > 0 {
            *st = OpenStats::default();
        }
        self.next_id = d.u32()?;
        for mk in self.markers.iter_mut() {
            if d.u64()? != mk.len() as u64 {
                return Err(CheckpointError::Payload(
                    "the marker lattice differs from the case".into(),
                ));
            }
            for m in mk.iter_mut() {
                *m = (d.f64()?, d.f64()?, one(d)?);
            }
        }
        Ok(())
    }
}
