//! The physics of weakly compressible multiphase SPH, one module per term:
//! [`eos`] (7), [`density`] (4), [`pressure`] (5), [`viscosity`] (6),
//! [`surface`] (8)–(10) with the three-fluid contact line of [`neumann`];
//! [`forces`] runs (5), (6) and (10) in one gather pass; [`drag`] sums the
//! force of the fluid on each obstacle; [`wall_pass`] extrapolates the
//! wall particles' pressure and velocity, [`repulsion`] is Monaghan's wall
//! repulsion.

pub mod density;
pub mod drag;
pub mod eos;
pub mod forces;
pub mod levels;
pub mod neumann;
pub mod pressure;
pub mod repulsion;
pub mod shifting;
pub mod surface;
pub mod viscosity;
pub mod wall_pass;

use crate::kernel::Kernel;
use crate::neighbors::NeighborList;
use crate::particles::{HaloFields, MAX_PHASES, Particles};
pub use density::DensityForm;
pub use eos::Tait;
pub use pressure::PressureForm;
pub use viscosity::ViscosityMean;

/// Everything the physics passes need to know about the fluids and numerics.
#[derive(Clone, Debug)]
pub struct Model {
    pub kernel: Kernel,
    /// The resolution levels and their pair kernels (one level: uniform).
    pub levels: levels::Levels,
    /// Equation of state of each phase.
    pub eos: Vec<Tait>,
    /// Dynamic viscosity of each phase.
    pub mu: Vec<f64>,
    /// σ for each pair of phases (symmetric, zero diagonal).
    pub sigma: [[f64; MAX_PHASES]; MAX_PHASES],
    pub p_background: f64,
    /// The density by the continuity equation (its δ-SPH diffusion and the
    /// phases summed instead), None: by summation (4) everywhere.
    pub continuity: Option<density::Continuity>,
    /// η² of eq. (6).
    pub eta2: f64,
    pub visc_mean: ViscosityMean,
    pub pressure_form: PressureForm,
    /// Φ(d) of [`crate::kernel::plane_fraction_table`] for the curvature's
    /// distance correction (see [`surface`]); empty disables it.
    pub plane_table: Vec<f64>,
    /// Constant body force (acceleration); only the first D entries are used.
    pub body_force: [f64; 3],
    /// Whether any σ is non-zero.
    pub surface_tension: bool,
    /// Coefficient A of particle shifting (0 = off), see [`shifting`].
    pub shifting: f64,
    /// Which particles next to another fluid take the whole shift.
    pub interface_shifting: shifting::InterfaceShifting,
    /// The partition form of (4) next to a continued fluid
    /// ([`density::partition_pass`]).
    pub partition: bool,
    /// Phases that move as one rigid body (not shifted), see
    /// [`crate::integrate::rigid`].
    pub rigid: [bool; MAX_PHASES],
    /// The walls at the current time (index = particle kind − 1), see
    /// [`crate::boundary::walls`].
    pub walls: Vec<wall_pass::WallState>,
    /// Cut-off distance r0 of the wall repulsion [m].
    pub wall_r0: f64,
    /// Strength s of the wall repulsion (D = s c²).
    pub wall_strength: f64,
    /// Static contact angle [rad] per wall, `[wall][a][b]` measured inside
    /// fluid a (NaN: none given); empty when no wall has one. See
    /// [`surface`].
    pub wetting: Vec<[[f64; MAX_PHASES]; MAX_PHASES]>,
    /// Particles closer to a wall than this get the contact-angle normal.
    pub wetting_band: f64,
    /// Neumann angle inside fluid a where it meets b and c,
    /// `contact_line[a][b][c]` [rad] (NaN: no correction for that triple),
    /// for the contact-line normal correction of [`surface`].
    pub contact_line: Box<[[[f64; MAX_PHASES]; MAX_PHASES]; MAX_PHASES]>,
    /// Per-fluid tensions σ_a with σ_ab = σ_a + σ_b, when exactly three
    /// fluids with all three pair tensions use the per-fluid colour form of
    /// the CSF force (see [`surface`]); None: the pairwise form.
    pub phase_sigma: Option<[f64; MAX_PHASES]>,
    /// Per axis: whether the net CSF force of a closed two-fluid
    /// interface is removed along it ([`surface::balance`]); false along an
    /// axis with a symmetry plane (the images carry the balance) and with
    /// `numerics.csf_balance = false`.
    pub csf_balance: [bool; 3],
    /// `numerics.curvature_distance_correction`: the curvature of the
    /// interface instead of the level set through each particle
    /// ([`surface::interface_curvature`]; needs [`Model::plane_table`]).
    pub distance_correction: bool,
}

impl Model {
    pub fn nphase(&self) -> usize {
        self.eos.len()
    }

    /// Whether particles of `phase` advance their density by the
    /// continuity equation (not by summation).
    #[inline]
    pub fn continued(&self, phase: u8) -> bool {
        self.continuity.is_some_and(|c| !c.summed[phase as usize])
    }
}

/// Evaluates density, pressure, wall values, normals and accelerations of
/// all owned particles from the current positions and velocities. The
/// halo's kinematics must be fresh.
pub fn evaluate<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    near: &mut NeighborList,
    model: &Model,
) {
    evaluate_with(p, nl, near, model, |_, _| false);
}

/// [`evaluate`] with a pass run right after the density pass (the open
/// boundaries' markers and buffer values); it returns whether it changed
/// any values (then the halo is refreshed again). `nl` is the Verlet list
/// (with its skin); the density pass writes into `near` the entries within
/// the support at the current positions, and the later passes read those.
pub fn evaluate_with<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    near: &mut NeighborList,
    model: &Model,
    mut after_density: impl FnMut(&mut Particles<D>, &NeighborList) -> bool,
) {
    let mut clock = PassClock::start();
    density::density_pass(p, nl, near, model);
    // the continuity pass reads the summed fluids' new volumes of its
    // neighbours, halo copies included (MPI ghosts, mirror images)
    if model
        .continuity
        .is_some_and(|c| c.summed.iter().any(|&s| s))
    {
        crate::parallel::refresh_halo(p, HaloFields::Thermo);
        if model.partition {
            density::partition_pass(p, near, model);
            crate::parallel::refresh_halo(p, HaloFields::Thermo);
        }
    }
    clock.lap(Pass::Density);
    let nl = &*near;
    let changed = after_density(p, nl);
    crate::parallel::refresh_halo(p, HaloFields::Thermo);
    if changed {
        crate::parallel::refresh_halo(p, HaloFields::Wall);
    }
    clock.lap(Pass::Continuity);
    if !model.walls.is_empty() {
        wall_pass::wall_pass(p, nl, model);
        crate::parallel::refresh_halo(p, HaloFields::Wall);
    }
    let split = model.pressure_form == PressureForm::Split && model.nphase() > 1;
    if split {
        pressure::own_pressure_pass(p, nl, model);
    }
    clock.lap(Pass::WallsOwnPressure);
    if model.surface_tension {
        surface::normal_pass(p, nl, model);
    }
    if model.surface_tension || split {
        crate::parallel::refresh_halo(p, HaloFields::Normals);
    }
    clock.lap(Pass::Normals);
    forces::force_pass(p, nl, model);
    clock.lap(Pass::Forces);
}

/// The passes of [`evaluate_with`], in order, as [`PASS_NS`] counts them.
#[derive(Clone, Copy, Debug)]
pub enum Pass {
    /// The density summation (and the `near` list it writes).
    Density,
    /// The continuity pass and the open boundaries (the `after_density`
    /// hook), with their halo refresh.
    Continuity,
    /// The wall values and the split pressure's own-phase sums.
    WallsOwnPressure,
    /// The colour normals.
    Normals,
    /// The accelerations.
    Forces,
}

impl Pass {
    /// Every pass, in evaluation order.
    pub const ALL: [Pass; 5] = [
        Pass::Density,
        Pass::Continuity,
        Pass::WallsOwnPressure,
        Pass::Normals,
        Pass::Forces,
    ];
    /// Its name in `dropsph bench`.
    pub fn name(self) -> &'static str {
        match self {
            Pass::Density => "density",
            Pass::Continuity => "continuity",
            Pass::WallsOwnPressure => "walls+own_pressure",
            Pass::Normals => "normals",
            Pass::Forces => "forces",
        }
    }
}

/// Wall-clock nanoseconds spent in each [`Pass`] by this process since it
/// started (read by `dropsph bench` before and after its timed steps).
pub static PASS_NS: [std::sync::atomic::AtomicU64; 5] =
    [const { std::sync::atomic::AtomicU64::new(0) }; 5];

/// Adds the time since the last lap to a pass's counter.
struct PassClock(std::time::Instant);

impl PassClock {
    fn start() -> Self {
        PassClock(std::time::Instant::now())
    }
    fn lap(&mut self, pass: Pass) {
        let now = std::time::Instant::now();
        PASS_NS[pass as usize].fetch_add(
            (now - self.0).as_nanos() as u64,
            std::sync::atomic::Ordering::Relaxed,
        );
        self.0 = now;
    }
}
