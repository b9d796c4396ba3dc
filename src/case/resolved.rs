//! The resolved case: every default chosen once, here.
//!
//! [`Case::resolve`] makes a [`Resolved`]: the case with each optional key
//! written out (what `case.toml` records, so that a run says how it ran)
//! and, beside it, the values the builder and the run read, in types
//! without `Option` ([`Numerics`], [`Output`], the equation of state of
//! each fluid, the names and defaults of walls and open faces). The
//! builder (`case::build`), the run and the bench take only a `Resolved`,
//! so no default is chosen anywhere else. The case-independent constants
//! are [`super::defaults`], the kernel's h/dx
//! [`crate::kernel::KernelKind::default_h_over_dx`], the sound speeds and
//! the background pressure the rule of [`super::sound`].

use super::{Case, OpenCaseKind, Resolution, defaults, sound};
use crate::kernel::KernelKind;
use crate::physics::density::InterfaceDensity;
use crate::physics::shifting::InterfaceShifting;
use crate::physics::surface::SurfaceForm;
use crate::physics::{DensityForm, PressureForm, ViscosityMean};

/// `[numerics]` with every default applied (the keys' meanings are those of
/// [`super::Numerics`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Numerics {
    pub kernel: KernelKind,
    pub h_over_dx: f64,
    pub cfl: f64,
    pub skin: f64,
    pub adaptive_skin: bool,
    pub viscosity_mean: ViscosityMean,
    pub pressure_form: PressureForm,
    pub density: DensityForm,
    /// δ of the diffusion term (read only with a continuity density).
    pub density_diffusion: f64,
    pub interface_diffusion: bool,
    /// In `h / c`; 0 where it is off or does not apply.
    pub interface_relaxation: f64,
    pub interface_density: InterfaceDensity,
    pub background_pressure: f64,
    pub velocity_scale: f64,
    /// Infinite without `numerics.max_dt`.
    pub max_dt: f64,
    /// None: the stability limits choose the step.
    pub fixed_dt: Option<f64>,
    pub shifting: f64,
    pub interface_shifting: InterfaceShifting,
    pub body_force: [f64; 3],
    pub wall_repulsion_distance: f64,
    pub wall_repulsion_strength: f64,
    pub contact_line: bool,
    /// As asked (it acts only with two fluids, see [`Case::csf_balance_applies`]).
    pub csf_balance: bool,
    pub curvature_distance_correction: bool,
    pub density_bound: f64,
    pub dt_floor: f64,
    pub surface_form: SurfaceForm,
}

/// The output schedule of `[case]`, defaults applied.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    pub history_interval: f64,
    pub frame_interval: f64,
    pub checkpoint_interval: f64,
    pub checkpoint_wall_interval: f64,
    pub checkpoints_kept: usize,
}

/// A fluid's equation of state (7), defaults applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidLaw {
    pub sound_speed: f64,
    pub gamma: f64,
}

/// A `[[wall]]`'s defaults applied.
#[derive(Clone, Debug, PartialEq)]
pub struct WallDefaults {
    pub name: String,
    pub slip: bool,
}

/// An `[[open]]` face's defaults applied.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenDefaults {
    pub name: String,
    /// The fluid an inlet brings in (index into `fluid`).
    pub fluid: usize,
    /// An outlet's pressure above the background [Pa].
    pub pressure: f64,
    /// An inlet's velocity [m/s] (zero for an outlet).
    pub velocity: Vec<f64>,
}

/// A case with every default applied (see the module docs). It reads as
/// the case itself (`Deref`), with the optional keys written out; its own
/// fields hold the values without `Option`.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    case: Case,
    pub numerics: Numerics,
    pub output: Output,
    /// One per `[[fluid]]`.
    pub fluids: Vec<FluidLaw>,
    /// One per `[[wall]]`.
    pub walls: Vec<WallDefaults>,
    /// One per `[[open]]`.
    pub opens: Vec<OpenDefaults>,
    /// The index of `initial.fluid`.
    pub gas: usize,
    pub initial_velocity: Vec<f64>,
    pub hydrostatic: bool,
}

impl std::ops::Deref for Resolved {
    type Target = Case;
    fn deref(&self) -> &Case {
        &self.case
    }
}

impl Resolved {
    /// The case with the optional keys written out.
    pub fn case(&self) -> &Case {
        &self.case
    }

    pub(super) fn of(input: &Case) -> Resolved {
        let mut c = input.clone();
        let d = c.case.dim;
        let dx = c.dx();
        c.resolution = Resolution {
            dx: Some(dx),
            particles_per_diameter: None,
        };
        let end = c.case.end_time;
        let output = Output {
            history_interval: *c.case.history_interval.get_or_insert(end / 200.0),
            frame_interval: *c.case.frame_interval.get_or_insert(end / 20.0),
            checkpoint_interval: *c.case.checkpoint_interval.get_or_insert(end / 10.0),
            checkpoint_wall_interval: *c.case.checkpoint_wall_interval.get_or_insert(600.0),
            checkpoints_kept: *c.case.checkpoints_kept.get_or_insert(3) as usize,
        };
        let periodic = c.periodic();
        c.domain.periodic.get_or_insert(periodic);
        let walls = c
            .wall
            .iter_mut()
            .enumerate()
            .map(|(i, w)| {
                w.velocity.get_or_insert(vec![0.0; d]);
                WallDefaults {
                    name: w.name.get_or_insert(format!("wall{i}")).clone(),
                    slip: *w.slip.get_or_insert(false),
                }
            })
            .collect();
        let hydrostatic = *c.initial.hydrostatic.get_or_insert(false);
        let gas = c.fluid_index(&c.initial.fluid).unwrap_or(0);
        let bg = c.initial.fluid.clone();
        let mut opens = Vec::with_capacity(c.open.len());
        for (i, o) in c.open.iter_mut().enumerate() {
            match o.kind {
                OpenCaseKind::Inlet => {
                    o.name.get_or_insert(format!("inlet{i}"));
                    o.fluid.get_or_insert(bg.clone());
                    o.velocity.get_or_insert(vec![0.0; d]);
                }
                OpenCaseKind::Outlet => {
                    o.name.get_or_insert(format!("outlet{i}"));
                    o.pressure.get_or_insert(0.0);
                }
            }
            opens.push(OpenDefaults {
                name: o.name.clone().unwrap_or_default(),
                fluid: o
                    .fluid
                    .as_deref()
                    .and_then(|f| input.fluid_index(f))
                    .unwrap_or(gas),
                pressure: o.pressure.unwrap_or(0.0),
                velocity: o.velocity.clone().unwrap_or_else(|| vec![0.0; d]),
            });
        }
        for f in c.fluid.iter_mut() {
            f.gamma.get_or_insert(defaults::GAMMA);
        }
        let initial_velocity = c.initial.velocity.get_or_insert(vec![0.0; d]).clone();
        let (numerics, sound_speeds) = Numerics::of(&c);
        let fluids: Vec<FluidLaw> = c
            .fluid
            .iter()
            .enumerate()
            .map(|(a, f)| FluidLaw {
                sound_speed: f.sound_speed.unwrap_or(sound_speeds[a]),
                gamma: f.gamma.unwrap_or(defaults::GAMMA),
            })
            .collect();
        numerics.write_into(&mut c);
        for (f, law) in c.fluid.iter_mut().zip(&fluids) {
            f.sound_speed = Some(law.sound_speed);
        }
        Resolved {
            case: c,
            numerics,
            output,
            fluids,
            walls,
            opens,
            gas,
            initial_velocity,
            hydrostatic,
        }
    }
}

impl Numerics {
    /// The defaults of a case (one whose non-numerics keys are filled: the
    /// sound-speed rule reads the initial and inlet velocities), and each
    /// fluid's sound speed by that rule.
    fn of(c: &Case) -> (Numerics, Vec<f64>) {
        let n = &c.numerics;
        let kind = c.kernel();
        let levels = c.refinement.is_some();
        let density = c.density_form();
        let interface_relaxation =
            n.interface_relaxation
                .unwrap_or(if c.interface_relaxation_applies() {
                    defaults::INTERFACE_RELAXATION
                } else {
                    0.0
                });
        // one fluid with levels: (5), as measured there
        // (docs/multi-resolution.md); with more, the split form in its
        // levels variant (pressure::weighted_levels_of)
        let pressure_form = n.pressure_form.unwrap_or(if levels && c.fluid.len() == 1 {
            PressureForm::Colagrossi
        } else {
            defaults::PRESSURE_FORM
        });
        let mut body_force = [0.0; 3];
        if let Some(g) = &n.body_force {
            body_force[..g.len()].copy_from_slice(g);
        }
        let scales = sound::Scales::of(c);
        let values = Numerics {
            kernel: kind,
            h_over_dx: c.h_over_dx(),
            cfl: n.cfl.unwrap_or(defaults::CFL),
            skin: n.skin.unwrap_or(defaults::SKIN),
            adaptive_skin: n.adaptive_skin.unwrap_or(defaults::ADAPTIVE_SKIN),
            viscosity_mean: n.viscosity_mean.unwrap_or(defaults::VISCOSITY_MEAN),
            pressure_form,
            density,
            density_diffusion: n.density_diffusion.unwrap_or(defaults::DENSITY_DIFFUSION),
            interface_diffusion: n.interface_diffusion.unwrap_or(false),
            interface_relaxation,
            interface_density: n.interface_density.unwrap_or_default(),
            background_pressure: n
                .background_pressure
                .unwrap_or(scales.background_pressure()),
            velocity_scale: n.velocity_scale.unwrap_or(scales.velocity),
            max_dt: n.max_dt.unwrap_or(f64::INFINITY),
            fixed_dt: n.fixed_dt,
            shifting: n.shifting.unwrap_or(defaults::SHIFTING),
            interface_shifting: n.interface_shifting.unwrap_or_default(),
            body_force,
            wall_repulsion_distance: n
                .wall_repulsion_distance
                .unwrap_or(defaults::WALL_REPULSION_DISTANCE),
            wall_repulsion_strength: n
                .wall_repulsion_strength
                .unwrap_or(defaults::WALL_REPULSION_STRENGTH),
            contact_line: n.contact_line.unwrap_or(defaults::CONTACT_LINE),
            csf_balance: n.csf_balance.unwrap_or(defaults::CSF_BALANCE),
            curvature_distance_correction: n
                .curvature_distance_correction
                .unwrap_or(defaults::CURVATURE_DISTANCE_CORRECTION),
            density_bound: n.density_bound.unwrap_or(defaults::DENSITY_BOUND),
            dt_floor: n.dt_floor.unwrap_or(defaults::DT_FLOOR),
            surface_form: n.surface_form.unwrap_or(SurfaceForm::PerFluid),
        };
        let sound_speeds = c
            .fluid
            .iter()
            .enumerate()
            .map(|(a, f)| scales.sound_speed(a, f.density))
            .collect();
        (values, sound_speeds)
    }

    /// Writes the values into the case's optional keys, for case.toml.
    /// Keys that did not exist when older case files were written stay
    /// out where they do not apply, so that such a file still reads as it
    /// ran (`main.rs`, resume): the density form when it is summation,
    /// the CSF balance without two fluids with a tension, the curvature
    /// correction without a tension, the interface relaxation where it
    /// does not apply, δ without a continuity density.
    fn write_into(&self, c: &mut Case) {
        let csf = c.csf_balance_applies();
        let tension = c.has_surface_tension();
        let relax = c.interface_relaxation_applies();
        let d = c.case.dim;
        let n = &mut c.numerics;
        n.kernel = Some(self.kernel);
        n.h_over_dx = Some(self.h_over_dx);
        n.cfl = Some(self.cfl);
        n.shifting = Some(self.shifting);
        n.skin = Some(self.skin);
        n.adaptive_skin = Some(self.adaptive_skin);
        n.viscosity_mean = Some(self.viscosity_mean);
        if self.density != DensityForm::Summation {
            n.density = Some(self.density);
        }
        if csf {
            n.csf_balance = Some(self.csf_balance);
        }
        if tension {
            n.curvature_distance_correction = Some(self.curvature_distance_correction);
        }
        if relax {
            n.interface_relaxation = Some(self.interface_relaxation);
        }
        if self.density.continuity() {
            n.density_diffusion = Some(self.density_diffusion);
        }
        n.pressure_form = Some(self.pressure_form);
        n.body_force.get_or_insert(self.body_force[..d].to_vec());
        n.wall_repulsion_distance = Some(self.wall_repulsion_distance);
        n.wall_repulsion_strength = Some(self.wall_repulsion_strength);
        n.contact_line = Some(self.contact_line);
        n.density_bound = Some(self.density_bound);
        n.dt_floor = Some(self.dt_floor);
        n.surface_form = Some(self.surface_form);
        n.velocity_scale = Some(self.velocity_scale);
        n.background_pressure = Some(self.background_pressure);
    }
}
