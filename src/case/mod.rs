//! Case files: schema, defaults, validation and `--set` overrides.
//!
//! A case file is TOML. Every table rejects unknown keys (serde
//! `deny_unknown_fields`), and [`Case::validate`] checks the values; every
//! error names the file, the key and what is allowed. [`Case::resolve`]
//! fills every default in, so that the resolved case written to an output
//! folder reproduces the run by itself.
//!
//! ```toml
//! [case]
//! name = "drop"
//! dim = 2
//! end_time = 1.0
//! frame_interval = 0.1      # VTU frames; 0 = none
//! history_interval = 0.01   # rows of history.csv
//!
//! [domain]
//! lo = [0.0, 0.0]
//! hi = [4.0, 4.0]
//! periodic = [true, true]
//!
//! [resolution]
//! particles_per_diameter = 30   # or: dx = 0.05
//!
//! [[fluid]]
//! name = "air"
//! density = 1.0
//! viscosity = 0.01
//!
//! [[fluid]]
//! name = "fuel"
//! density = 83.0
//! viscosity = 0.05
//!
//! [surface_tension]
//! "air-fuel" = 1.0
//!
//! [initial]
//! fluid = "air"                 # fills the domain
//!
//! [[region]]
//! fluid = "fuel"
//! shape = "sphere"              # a circle in 2D
//! center = [2.0, 2.0]
//! radius = 1.0
//! ```
//!
//! Walls, inlets and outlets, the droplet experiment and resolution levels
//! have their own tables: [`WallCase`], [`OpenCase`], [`droplet`] and
//! [`refinement`].

pub mod build;
pub mod droplet;
pub mod locate;
pub mod refinement;
pub mod resolved;
pub mod sound;

use crate::kernel::KernelKind;
use crate::physics::ViscosityMean;

pub use resolved::Resolved;

/// The defaults of `[numerics]` and of the fluids that do not depend on
/// the case; [`resolved`] applies them (the only reader besides the
/// validation's estimates). The kernel's h/dx is
/// [`KernelKind::default_h_over_dx`]; the sound speeds and the background
/// pressure come from [`sound`].
pub mod defaults {
    use crate::physics::{PressureForm, ViscosityMean};
    pub const CFL: f64 = 0.25;
    /// δ of the continuity density's diffusion term (`physics::density`).
    pub const DENSITY_DIFFUSION: f64 = 0.1;
    pub const SHIFTING: f64 = 2.0;
    pub const SKIN: f64 = 0.15;
    pub const ADAPTIVE_SKIN: bool = true;
    pub const VISCOSITY_MEAN: ViscosityMean = ViscosityMean::Interface;
    pub const PRESSURE_FORM: PressureForm = PressureForm::Split;
    pub const WALL_REPULSION_DISTANCE: f64 = 0.75;
    pub const WALL_REPULSION_STRENGTH: f64 = 1.0;
    pub const CONTACT_LINE: bool = true;
    /// `numerics.csf_balance` (see `physics::surface::balance`).
    pub const CSF_BALANCE: bool = true;
    /// `numerics.curvature_distance_correction` (see
    /// `physics::surface::interface_curvature`).
    pub const CURVATURE_DISTANCE_CORRECTION: bool = true;
    /// `numerics.interface_relaxation` where a continued fluid meets
    /// another (`physics::density::continuity_pass`), in `h / c`.
    pub const INTERFACE_RELAXATION: f64 = 1.0;
    pub const DENSITY_BOUND: f64 = 0.5;
    pub const DT_FLOOR: f64 = 1e-4;
    pub const GAMMA: f64 = 7.0;
}
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// An error in a case file, naming the file, the line (where the key is
/// in the text) and the key.
#[derive(Debug)]
pub struct CaseError {
    pub file: String,
    pub msg: String,
    /// The line of the key in the file, when it is there (a key set by
    /// `--set` or expanded from `[droplet]` has none).
    pub line: Option<usize>,
}

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.msg),
            None => write!(f, "{}: {}", self.file, self.msg),
        }
    }
}

impl std::error::Error for CaseError {}

/// Rewrites a schema (serde) or validation message so that it names the
/// key with its full path, suggests the nearest valid key or value for a
/// misspelt one, and finds the key's line in the text.
fn locate_error(msg: &str, lines: &locate::KeyLines) -> (String, Option<usize>) {
    let msg = msg.trim_end();
    // validation messages: "key `a[1].b`: ..." or "table `a`: ..."
    if let Some(rest) = msg
        .strip_prefix("key `")
        .or_else(|| msg.strip_prefix("table `"))
        && let Some(end) = rest.find('`')
    {
        let key = &rest[..end];
        return (msg.to_string(), lines.line_of(key));
    }
    // schema messages: "<what>\nin `table.key`"
    let (what, table) = match msg.rfind("\nin `") {
        Some(i) => (
            msg[..i].trim(),
            msg[i + 5..].trim().trim_matches('`').to_string(),
        ),
        None => (msg, String::new()),
    };
    let join = |t: &str, k: &str| {
        if t.is_empty() {
            k.to_string()
        } else {
            format!("{t}.{k}")
        }
    };
    let quoted = |prefix: &str| {
        what.strip_prefix(prefix)
            .and_then(|r| r.split('`').next())
            .map(str::to_string)
    };
    let allowed = locate::expected_names(what);
    if let Some(field) = quoted("unknown field `") {
        let path = join(&table, &field);
        let (full, line) = lines
            .find(&path)
            .filter(|(p, _)| p.ends_with(&field))
            .map_or((path.clone(), None), |(p, l)| (p, Some(l)));
        let hint = match locate::nearest(&field, &allowed) {
            Some(n) => format!("; did you mean `{n}`?"),
            None => String::new(),
        };
        return (
            format!(
                "key `{full}`: unknown key{hint} (allowed here: {})",
                allowed.join(", ")
            ),
            line,
        );
    }
    if let Some(field) = quoted("missing field `") {
        let path = join(&table, &field);
        return (
            format!("key `{path}`: missing (it is required)"),
            lines.line_of(&table),
        );
    }
    if table.is_empty() {
        return (what.to_string(), None);
    }
    let (full, line) = lines
        .find(&table)
        .map_or((table.clone(), None), |(p, l)| (p, Some(l)));
    let full = if full.ends_with(table.rsplit('.').next().unwrap_or("")) {
        full
    } else {
        table.clone()
    };
    let hint = match quoted("unknown variant `") {
        Some(v) => match locate::nearest(&v, &allowed) {
            Some(n) => format!("; did you mean `{n}`?"),
            None => String::new(),
        },
        None => String::new(),
    };
    (format!("key `{full}`: {what}{hint}"), line)
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub case: Meta,
    pub domain: DomainSpec,
    pub resolution: Resolution,
    #[serde(default)]
    pub numerics: Numerics,
    pub fluid: Vec<Fluid>,
    #[serde(default)]
    pub surface_tension: BTreeMap<String, f64>,
    pub initial: Initial,
    #[serde(default)]
    pub region: Vec<Region>,
    #[serde(default)]
    pub wall: Vec<WallCase>,
    #[serde(default)]
    pub open: Vec<OpenCase>,
    /// The droplet experiment (see [`droplet`]); its channel is expanded
    /// into the other tables when the case is read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplet: Option<droplet::DropletSpec>,
    /// Resolution levels in fixed regions (see [`refinement`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<refinement::Refinement>,
}

/// An inlet or outlet on a face of the domain (see `boundary::open`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OpenCase {
    /// Name used in messages (default `inlet<i>` / `outlet<i>`).
    #[serde(default)]
    pub name: Option<String>,
    /// "x-", "x+", "y-", "y+", "z-" or "z+".
    pub face: String,
    pub kind: OpenCaseKind,
    /// Inlet: the fluid that flows in (default `initial.fluid`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid: Option<String>,
    /// Inlet: the inflow velocity [m/s] (default zero), pointing into the
    /// domain or zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Inlet: time [s] from which the inflow is `change_velocity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub change_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub change_velocity: Option<Vec<f64>>,
    /// Inlet: the inflow rises smoothly from zero to `velocity` over the
    /// first `ramp_time` seconds, `u(t) = u_in (1 − cos(π t/T))/2` (default
    /// 0: at once). A flow started from rest this way sends no acoustic
    /// pulse through the channel, unlike a sudden start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_time: Option<f64>,
    /// Inlet: "uniform" (default) or "parabolic": the laminar profile
    /// `u_in Π 4 s (1 − s)` across every transverse axis that is not
    /// periodic (walls on both of its faces), `velocity` its peak; the
    /// Schäfer–Turek channel's inflow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<OpenProfile>,
    /// Outlet: the imposed pressure [Pa], relative to the background
    /// pressure (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
}

/// The inflow's shape across an inlet face.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OpenProfile {
    Uniform,
    Parabolic,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OpenCaseKind {
    Inlet,
    Outlet,
}

impl OpenCase {
    fn validate(&self, i: usize, c: &Case) -> Result<(), String> {
        let d = c.case.dim;
        let key = |k: &str| format!("open[{i}].{k}");
        let Some((axis, upper)) = parse_face(&self.face).filter(|(a, _)| *a < d) else {
            return Err(format!(
                "key `{}`: allowed \"x-\" … \"{}+\" (got {:?})",
                key("face"),
                ["x", "y", "z"][d - 1],
                self.face
            ));
        };
        let inlet = self.kind == OpenCaseKind::Inlet;
        let only = |k: &str, present: bool, kind: &str| {
            if present {
                Err(format!(
                    "key `{}`: only allowed for kind = \"{kind}\"",
                    key(k)
                ))
            } else {
                Ok(())
            }
        };
        if inlet {
            only("pressure", self.pressure.is_some(), "outlet")?;
        } else {
            only("fluid", self.fluid.is_some(), "inlet")?;
            only("velocity", self.velocity.is_some(), "inlet")?;
            only("change_time", self.change_time.is_some(), "inlet")?;
            only("change_velocity", self.change_velocity.is_some(), "inlet")?;
            only("ramp_time", self.ramp_time.is_some(), "inlet")?;
            only("profile", self.profile.is_some(), "inlet")?;
        }
        if self.profile == Some(OpenProfile::Parabolic) {
            let periodic = c.periodic();
            for a in (0..d).filter(|&a| a != axis && !periodic[a]) {
                for up in [false, true] {
                    if !c.wall.iter().any(|w| w.face() == Some((a, up))) {
                        return Err(format!(
                            "key `{}`: a parabolic profile needs walls on both faces of axis {a} (the face \"{}{}\" has none)",
                            key("profile"),
                            ["x", "y", "z"][a],
                            if up { '+' } else { '-' }
                        ));
                    }
                }
            }
            if (0..d).all(|a| a == axis || periodic[a]) {
                return Err(format!(
                    "key `{}`: a parabolic profile needs an axis across the face with walls on both sides (every other axis is periodic)",
                    key("profile")
                ));
            }
        }
        if let Some(t) = self.ramp_time
            && !(t >= 0.0 && t.is_finite())
        {
            return Err(format!(
                "key `{}`: must be ≥ 0 s (got {t})",
                key("ramp_time")
            ));
        }
        if let (Some(r), Some(tc)) = (self.ramp_time, self.change_time)
            && tc < r
        {
            return Err(format!(
                "key `{}`: the change ({tc} s) must come after the ramp (`ramp_time` {r} s)",
                key("change_time")
            ));
        }
        if let Some(f) = &self.fluid
            && c.fluid_index(f).is_none()
        {
            return Err(format!(
                "key `{}`: unknown fluid {f:?} (fluids: {})",
                key("fluid"),
                c.fluid_names()
            ));
        }
        let inward = if upper { -1.0 } else { 1.0 };
        for (k, v) in [
            ("velocity", &self.velocity),
            ("change_velocity", &self.change_velocity),
        ] {
            let Some(v) = v else { continue };
            vec_len(&key(k), v, d)?;
            if inward * v[axis] < 0.0 {
                return Err(format!(
                    "key `{}`: an inlet's velocity must point into the domain (component {axis} {} 0; got {})",
                    key(k),
                    if upper { "≤" } else { "≥" },
                    v[axis]
                ));
            }
        }
        match (self.change_time, &self.change_velocity) {
            (Some(t), Some(_)) if !(t >= 0.0 && t.is_finite()) => {
                return Err(format!(
                    "key `{}`: must be ≥ 0 s (got {t})",
                    key("change_time")
                ));
            }
            (Some(_), Some(_)) | (None, None) => {}
            _ => {
                return Err(format!(
                    "key `{}`: `change_time` and `change_velocity` go together",
                    key("change_time")
                ));
            }
        }
        if let Some(p) = self.pressure
            && !p.is_finite()
        {
            return Err(format!("key `{}`: must be finite", key("pressure")));
        }
        if c.domain.periodic.as_ref().is_some_and(|p| p[axis]) {
            return Err(format!(
                "key `{}`: axis {axis} is periodic (`domain.periodic`); an open boundary needs a non-periodic axis",
                key("face")
            ));
        }
        if let Some(j) = c.wall.iter().position(|w| w.face() == Some((axis, upper))) {
            return Err(format!(
                "key `{}`: the face {:?} already has `wall[{j}]`",
                key("face"),
                self.face
            ));
        }
        if c.symmetry_faces().contains(&(axis, upper)) {
            return Err(format!(
                "key `{}`: the face {:?} is a symmetry plane",
                key("face"),
                self.face
            ));
        }
        if let Some(j) = c.open[..i]
            .iter()
            .position(|o| parse_face(&o.face) == Some((axis, upper)))
        {
            return Err(format!(
                "key `{}`: the face {:?} already has `open[{j}]`",
                key("face"),
                self.face
            ));
        }
        Ok(())
    }
}

/// A solid wall (see `boundary::walls`): a face of the domain (`face =
/// "y-"`, the wall fills the layers beyond it), a box obstacle (`lo`,
/// `hi`) or a ball obstacle, a sphere in 3D and a circle in 2D (`center`,
/// `radius`). The force the fluid exerts on an obstacle is written to
/// history.csv (`<name>_fx`, …; see `physics::drag`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallCase {
    /// Name used in messages and output (default `wall<i>`).
    #[serde(default)]
    pub name: Option<String>,
    /// "x-", "x+", "y-", "y+", "z-" or "z+".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Centre [m] of a ball obstacle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// Radius [m] of a ball obstacle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Wall velocity [m/s] (default zero); a face wall may only slide along
    /// itself, an obstacle is fixed.
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    /// Time [s] from which the wall moves at `change_velocity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub change_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub change_velocity: Option<Vec<f64>>,
    /// Free-slip instead of no-slip (default false).
    #[serde(default)]
    pub slip: Option<bool>,
    /// Static contact angles [degrees] where an interface meets this wall,
    /// `"a-b" = θ` measured inside fluid a (default: none, the wall is
    /// neutral to the colour function).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_angle: Option<BTreeMap<String, f64>>,
}

/// Parses a face name "x-" … "z+" into (axis, upper).
pub fn parse_face(face: &str) -> Option<(usize, bool)> {
    let b = face.as_bytes();
    if b.len() != 2 {
        return None;
    }
    let axis = match b[0] {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return None,
    };
    let upper = match b[1] {
        b'-' => false,
        b'+' => true,
        _ => return None,
    };
    Some((axis, upper))
}

impl WallCase {
    /// (axis, upper) of a face wall.
    pub fn face(&self) -> Option<(usize, bool)> {
        self.face.as_deref().and_then(parse_face)
    }

    fn validate(&self, i: usize, d: usize, fluids: &[&str]) -> Result<(), String> {
        let key = |k: &str| format!("wall[{i}].{k}");
        let ball = self.center.is_some() || self.radius.is_some();
        match (&self.face, &self.lo, &self.hi) {
            (None, None, None) if ball => {
                let Some(c) = &self.center else {
                    return Err(format!(
                        "table `wall[{i}]`: a ball obstacle needs `center` as well as `radius`"
                    ));
                };
                vec_len(&key("center"), c, d)?;
                match self.radius {
                    Some(r) if r > 0.0 && r.is_finite() => {}
                    Some(r) => {
                        return Err(format!(
                            "key `{}`: must be a positive length [m] (got {r})",
                            key("radius")
                        ));
                    }
                    None => {
                        return Err(format!(
                            "table `wall[{i}]`: a ball obstacle needs `radius` as well as `center`"
                        ));
                    }
                }
            }
            (Some(f), None, None) if !ball => {
                let ok = parse_face(f).is_some_and(|(a, _)| a < d);
                if !ok {
                    let allowed = if d == 2 {
                        "\"x-\", \"x+\", \"y-\", \"y+\""
                    } else {
                        "\"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\""
                    };
                    return Err(format!(
                        "key `{}`: allowed {allowed} (got {f:?})",
                        key("face")
                    ));
                }
            }
            (None, Some(lo), Some(hi)) if !ball => {
                vec_len(&key("lo"), lo, d)?;
                vec_len(&key("hi"), hi, d)?;
                if (0..d).any(|k| !(hi[k] > lo[k])) {
                    return Err(format!(
                        "key `{}`: must exceed `{}` on every axis",
                        key("hi"),
                        key("lo")
                    ));
                }
            }
            _ => {
                return Err(format!(
                    "table `wall[{i}]`: give one of `face` (a face of the domain), both `lo` and `hi` (a box obstacle) or both `center` and `radius` (a ball obstacle)"
                ));
            }
        }
        for (k, v) in [
            ("velocity", &self.velocity),
            ("change_velocity", &self.change_velocity),
        ] {
            let Some(v) = v else { continue };
            vec_len(&key(k), v, d)?;
            match self.face() {
                Some((a, _)) if v[a] != 0.0 => {
                    return Err(format!(
                        "key `{}`: a face wall can only slide along itself; component {a} must be 0 (got {})",
                        key(k),
                        v[a]
                    ));
                }
                None if v.iter().any(|x| *x != 0.0) => {
                    return Err(format!(
                        "key `{}`: obstacles are fixed; the velocity must be zero",
                        key(k)
                    ));
                }
                _ => {}
            }
        }
        for (pair, &deg) in self.contact_angle.iter().flatten() {
            let parts: Vec<&str> = pair.split('-').collect();
            let ok = parts.len() == 2
                && parts[0] != parts[1]
                && parts.iter().all(|p| fluids.iter().any(|f| f == p));
            if !ok {
                return Err(format!(
                    "key `{}.{pair}`: must name two different fluids as \"a-b\" (fluids: {})",
                    key("contact_angle"),
                    fluids.join(", ")
                ));
            }
            if !(deg > 0.0 && deg < 180.0) {
                return Err(format!(
                    "key `{}.{pair}`: allowed 0 < θ < 180 degrees (got {deg})",
                    key("contact_angle")
                ));
            }
        }
        match (self.change_time, &self.change_velocity) {
            (Some(t), Some(_)) => {
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(format!(
                        "key `{}`: must be ≥ 0 s (got {t})",
                        key("change_time")
                    ));
                }
            }
            (None, None) => {}
            _ => {
                return Err(format!(
                    "key `{}`: `change_time` and `change_velocity` go together",
                    key("change_time")
                ));
            }
        }
        Ok(())
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    #[serde(default = "default_name")]
    pub name: String,
    pub dim: usize,
    pub end_time: f64,
    /// Simulated time between VTU frames; 0 writes only the first and last.
    #[serde(default)]
    pub frame_interval: Option<f64>,
    /// Simulated time between rows of history.csv (default end_time/200).
    #[serde(default)]
    pub history_interval: Option<f64>,
    /// Simulated time between checkpoints (default end_time/10; 0 = only
    /// by wall time), see `checkpoint`.
    #[serde(default)]
    pub checkpoint_interval: Option<f64>,
    /// Wall-clock seconds between checkpoints (default 600; 0 = only by
    /// simulated time).
    #[serde(default)]
    pub checkpoint_wall_interval: Option<f64>,
    /// How many checkpoints to keep (default 3, at least 1).
    #[serde(default)]
    pub checkpoints_kept: Option<u32>,
}

fn default_name() -> String {
    "case".into()
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    #[serde(default)]
    pub periodic: Option<Vec<bool>>,
    /// Faces that are symmetry planes (mirror particles), e.g. ["z-"]:
    /// a symmetric case runs on a half or a quarter of its domain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<Vec<String>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Initial particle spacing [m].
    #[serde(default)]
    pub dx: Option<f64>,
    /// Particles across the diameter of the smallest sphere region.
    #[serde(default)]
    pub particles_per_diameter: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    #[serde(default)]
    pub kernel: Option<KernelKind>,
    /// h / dx (default 2.0 for Wendland, 1.0 for the quintic spline).
    #[serde(default)]
    pub h_over_dx: Option<f64>,
    /// Acoustic Courant number (default 0.25).
    #[serde(default)]
    pub cfl: Option<f64>,
    /// Verlet skin as a fraction of the kernel support (default 0.15); with
    /// `adaptive_skin` the widest skin.
    #[serde(default)]
    pub skin: Option<f64>,
    /// Narrow the skin while the particles move slowly (default true), see
    /// `neighbors::skin`.
    #[serde(default)]
    pub adaptive_skin: Option<bool>,
    /// How the viscosities of two fluids combine in (6): "interface"
    /// (default: harmonic for shear, arithmetic for the relative velocity
    /// along the interface normal), "harmonic" or "arithmetic" (the
    /// paper's), see `physics::viscosity`.
    #[serde(default)]
    pub viscosity_mean: Option<ViscosityMean>,
    /// Pressure-gradient form: "split" (default: density-weighted smooth
    /// pressures, shared fluctuations), "density-weighted" or "colagrossi"
    /// (the paper's eq. 5), see `physics::pressure`.
    #[serde(default)]
    pub pressure_form: Option<crate::physics::PressureForm>,
    /// How the density is found: "summation" (the paper's eq. 4; the
    /// default with one resolution level in 2D, or with one fluid),
    /// "continuity" (the continuity equation with a δ-SPH diffusion term;
    /// the default with `[refinement]` and one fluid, and on one level the
    /// control of a run with levels) or "continuity-gas" (the continuity
    /// equation in `initial.fluid`, eq. 4 in every other fluid; the
    /// default with more than one fluid in 3D, and with `[refinement]`),
    /// see `physics::density`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<crate::physics::DensityForm>,
    /// δ of the continuity density's diffusion term (default 0.1; only
    /// with `density = "continuity"` or `"continuity-gas"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_diffusion: Option<f64>,
    /// The δ-SPH term also within a support of another fluid, over the
    /// particle's own fluid, with Antuono's correction by its renormalised
    /// density gradient (default false: no term there), see
    /// `physics::density::continuity_pass`. An experiment of issue 18.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_diffusion: Option<bool>,
    /// Within a support of another fluid the continuity density relaxes to
    /// the number density (4) over this many `h / c` (default 1 where a
    /// continued fluid meets another; 0 = off), see
    /// `physics::density::continuity_pass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_relaxation: Option<f64>,
    /// Background pressure [Pa] (default: the case's pressure scale, see
    /// [`sound`]).
    #[serde(default)]
    pub background_pressure: Option<f64>,
    /// Velocity scale U [m/s] for the sound-speed rule (default: derived).
    #[serde(default)]
    pub velocity_scale: Option<f64>,
    /// Largest time step [s] (default: none).
    #[serde(default)]
    pub max_dt: Option<f64>,
    /// A constant time step [s] instead of the stability limits (default:
    /// none; for time-step studies: too large a step makes the run stop as
    /// unstable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed_dt: Option<f64>,
    /// Particle-shifting coefficient A (0 = off; default 2), see
    /// `physics::shifting`.
    #[serde(default)]
    pub shifting: Option<f64>,
    /// Within a support of another fluid, which particles take the normal
    /// part of the shift too (default `"tangential"`: none), see
    /// `physics::shifting`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_shifting: Option<crate::physics::shifting::InterfaceShifting>,
    /// The summed fluids' density next to a continued one (default
    /// `"number"`: (4) over every neighbour; `"partition"`: see
    /// `physics::density::partition_pass`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_density: Option<crate::physics::density::InterfaceDensity>,
    /// Constant body force (acceleration) [m/s²] (default zero).
    #[serde(default)]
    pub body_force: Option<Vec<f64>>,
    /// Cut-off distance r0 of the wall repulsion, in units of dx (default
    /// 0.75), see `boundary::walls`.
    #[serde(default)]
    pub wall_repulsion_distance: Option<f64>,
    /// Strength s of the wall repulsion, D = s c² (default 1; 0 = off).
    #[serde(default)]
    pub wall_repulsion_strength: Option<f64>,
    /// The three-fluid contact-line normal correction (Neumann angles,
    /// `physics::surface`); default true, used only where three fluids meet.
    #[serde(default)]
    pub contact_line: Option<bool>,
    /// Remove the net CSF force of the closed interface of two fluids
    /// (default true; `physics::surface::balance`): the discrete force
    /// does not integrate to zero over a closed surface as (10) does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csf_balance: Option<bool>,
    /// Correct each particle's curvature from that of the level set
    /// through it to that of the interface, `κ / (1 + δ κ/(d−1))` (default
    /// true; `physics::surface`): the Laplace jump σκ right, at the cost
    /// of the capillary modes' stiffness (docs/surface-tension.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curvature_distance_correction: Option<bool>,
    /// The run stops as unstable when a fluid density leaves
    /// ρ0 (1 ± bound) (default 0.5).
    #[serde(default)]
    pub density_bound: Option<f64>,
    /// The run stops when the time step falls below this fraction of the
    /// first step (default 1e-4).
    #[serde(default)]
    pub dt_floor: Option<f64>,
    /// Form of the CSF force with three fluids: "per-fluid" (default; σ_ab
    /// split into σ_a + σ_b, one colour per fluid) or "pairwise" (one
    /// colour per pair), see `physics::surface`.
    #[serde(default)]
    pub surface_form: Option<crate::physics::surface::SurfaceForm>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    pub name: String,
    /// Nominal density ρ_nom [kg/m³].
    pub density: f64,
    /// Dynamic viscosity μ [Pa s].
    pub viscosity: f64,
    /// Polytropic exponent γ of the Tait law (default 7).
    #[serde(default)]
    pub gamma: Option<f64>,
    /// Artificial sound speed c [m/s] (default: the sound-speed rule).
    #[serde(default)]
    pub sound_speed: Option<f64>,
    /// Move all particles of this fluid as one rigid body in translation
    /// (default false): a drop that cannot deform, whose drag is compared
    /// with a rigid sphere's (see `integrate::rigid`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid: Option<bool>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// The fluid that fills the domain outside all regions.
    pub fluid: String,
    /// Uniform initial velocity [m/s] (default zero).
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    /// An analytic initial velocity field added to the uniform one.
    #[serde(default)]
    pub field: Option<VelocityField>,
    /// Start from the hydrostatic pressure of the body force, p = ρ|g|
    /// (s_top − s), s the height against g (default false).
    #[serde(default)]
    pub hydrostatic: Option<bool>,
    /// The sudden load: at `load_time` every particle of the initial fluid
    /// takes `load_velocity` at once (walls and inlets switch by their own
    /// `change_time`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_velocity: Option<Vec<f64>>,
    /// Load earlier, as soon as the kinetic energy [J; per metre of depth
    /// in 2D] of the fluids other than the initial one falls below this;
    /// walls and inlets that switch at `load_time` switch with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_below_ke: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum VelocityField {
    /// u = U sin(kx) cos(ky), v = −U cos(kx) sin(ky) with k = 2π/L_x
    /// (in the x–y plane; the domain must be square in x and y).
    TaylorGreen { amplitude: f64 },
}

/// An initial region of one fluid. Keys by shape: `sphere` (a circle in
/// 2D) takes `center`, `radius` and optionally a one-mode perturbation
/// `mode` n, `amplitude` A — 2D `r(θ) = R (1 + A cos nθ)`, 3D
/// `r(θ) = R (1 + A P_n(cos θ))`, θ from the x axis; `box` takes `lo`, `hi`.
/// Later regions overwrite earlier ones.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Region {
    pub fluid: String,
    pub shape: ShapeKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Initial velocity of this region [m/s] (default: the initial one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// A sphere takes exactly its volume: the N = V/dV lattice points
    /// nearest its centre instead of those inside it (default false; the
    /// droplet stamp sets it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact_volume: Option<bool>,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    Sphere,
    Box,
}

/// A validated region shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Sphere {
        center: Vec<f64>,
        radius: f64,
        mode: u32,
        amplitude: f64,
    },
    Box {
        lo: Vec<f64>,
        hi: Vec<f64>,
    },
}

impl Region {
    /// The shape; call after validation.
    pub fn shape(&self) -> Shape {
        match self.shape {
            ShapeKind::Sphere => Shape::Sphere {
                center: self.center.clone().unwrap_or_default(),
                radius: self.radius.unwrap_or(0.0),
                mode: self.mode.unwrap_or(0),
                amplitude: self.amplitude.unwrap_or(0.0),
            },
            ShapeKind::Box => Shape::Box {
                lo: self.lo.clone().unwrap_or_default(),
                hi: self.hi.clone().unwrap_or_default(),
            },
        }
    }

    fn validate(&self, i: usize, d: usize, dom: &DomainSpec) -> Result<(), String> {
        let need = |key: &str, present: bool| {
            if present {
                Ok(())
            } else {
                Err(format!(
                    "key `region[{i}].{key}`: required for shape = {:?}",
                    self.shape
                ))
            }
        };
        let forbid = |key: &str, present: bool| {
            if present {
                Err(format!(
                    "key `region[{i}].{key}`: not allowed for shape = {:?}",
                    self.shape
                ))
            } else {
                Ok(())
            }
        };
        match self.shape {
            ShapeKind::Sphere => {
                need("center", self.center.is_some())?;
                need("radius", self.radius.is_some())?;
                forbid("lo", self.lo.is_some())?;
                forbid("hi", self.hi.is_some())?;
                let center = self.center.as_deref().unwrap_or_default();
                let radius = self.radius.unwrap_or(0.0);
                vec_len(&format!("region[{i}].center"), center, d)?;
                positive(&format!("region[{i}].radius"), radius)?;
                if let Some(a) = self.amplitude
                    && !(a.abs() < 0.5)
                {
                    return Err(format!(
                        "key `region[{i}].amplitude`: allowed |A| < 0.5 (got {a})"
                    ));
                }
                if let Some(m) = self.mode
                    && !(1..=12).contains(&m)
                {
                    return Err(format!("key `region[{i}].mode`: allowed 1 … 12 (got {m})"));
                }
                if self.amplitude.is_some() != self.mode.is_some() {
                    return Err(format!(
                        "key `region[{i}].mode`: `mode` and `amplitude` go together"
                    ));
                }
                for k in 0..d {
                    let l = dom.hi[k] - dom.lo[k];
                    // a symmetry plane cuts the sphere on purpose
                    let mirrored = dom
                        .symmetry
                        .as_deref()
                        .unwrap_or_default()
                        .iter()
                        .any(|f| parse_face(f).is_some_and(|(a, _)| a == k));
                    if 2.0 * radius > l && !mirrored {
                        return Err(format!(
                            "key `region[{i}].radius`: the sphere (diameter {}) does not fit in the domain (axis {k} length {l})",
                            2.0 * radius
                        ));
                    }
                    if !(center[k] >= dom.lo[k] && center[k] <= dom.hi[k]) {
                        return Err(format!(
                            "key `region[{i}].center`: lies outside the domain (axis {k}: {} not in [{}, {}])",
                            center[k], dom.lo[k], dom.hi[k]
                        ));
                    }
                }
            }
            ShapeKind::Box => {
                need("lo", self.lo.is_some())?;
                need("hi", self.hi.is_some())?;
                for key in ["center", "radius", "mode", "amplitude"] {
                    let present = match key {
                        "center" => self.center.is_some(),
                        "radius" => self.radius.is_some(),
                        "mode" => self.mode.is_some(),
                        _ => self.amplitude.is_some(),
                    };
                    forbid(key, present)?;
                }
                let (lo, hi) = (
                    self.lo.as_deref().unwrap_or_default(),
                    self.hi.as_deref().unwrap_or_default(),
                );
                vec_len(&format!("region[{i}].lo"), lo, d)?;
                vec_len(&format!("region[{i}].hi"), hi, d)?;
                if (0..d).any(|k| !(hi[k] > lo[k])) {
                    return Err(format!(
                        "key `region[{i}].hi`: must exceed `region[{i}].lo` on every axis"
                    ));
                }
                if let Some(k) = (0..d).find(|&k| hi[k] <= dom.lo[k] || lo[k] >= dom.hi[k]) {
                    return Err(format!(
                        "key `region[{i}].lo`: the box lies outside the domain (axis {k}: [{}, {}] against [{}, {}])",
                        lo[k], hi[k], dom.lo[k], dom.hi[k]
                    ));
                }
            }
        }
        if let Some(v) = &self.velocity {
            vec_len(&format!("region[{i}].velocity"), v, d)?;
        }
        Ok(())
    }
}

impl Case {
    /// Parses a case from TOML text; `file` names the source in errors.
    /// `overrides` are `key.path=value` strings applied before parsing.
    pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<Case, CaseError> {
        let plain = |msg: String| CaseError {
            file: file.to_string(),
            msg,
            line: None,
        };
        let lines = locate::KeyLines::scan(text);
        // keys given by --set have no line in the file
        let overridden: Vec<String> = overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
            .map(|k| {
                k.split('.')
                    .map(|seg| match seg.parse::<usize>() {
                        Ok(i) => format!("[{i}]"),
                        Err(_) => format!(".{seg}"),
                    })
                    .collect::<String>()
                    .trim_start_matches('.')
                    .replace(".[", "[")
            })
            .collect();
        let located = |msg: String| {
            let (mut msg, mut line) = locate_error(&msg, &lines);
            if let Some(k) = overridden
                .iter()
                .find(|k| msg.starts_with(&format!("key `{k}`")))
            {
                line = None;
                msg.push_str(&format!(" (set by --set {k}=…)"));
            }
            CaseError {
                file: file.to_string(),
                msg,
                line,
            }
        };
        let mut table: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            CaseError {
                file: file.to_string(),
                msg: format!("not valid TOML: {}", e.message().trim_end()),
                line,
            }
        })?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| plain(format!("--set {o}: {m}")))?;
        }
        droplet::expand(&mut table).map_err(located)?;
        let case: Case =
            Case::deserialize(toml::Value::Table(table)).map_err(|e| located(e.to_string()))?;
        case.validate().map_err(located)?;
        // the defaults it derives (sound speeds, pressure scale) must be
        // valid too
        let resolved = case.resolve();
        resolved
            .validate()
            .and_then(|()| resolved.check_derived())
            .map_err(|m| located(format!("{m} (after the defaults are derived)")))?;
        Ok(case)
    }

    /// Reads and parses a case file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: file.clone(),
            msg: format!("cannot read: {e}"),
            line: None,
        })?;
        Case::parse(&text, &file, overrides)
    }

    pub fn fluid_index(&self, name: &str) -> Option<usize> {
        self.fluid.iter().position(|f| f.name == name)
    }

    /// σ of a pair of fluids, if given (either order of the names).
    pub fn sigma(&self, a: usize, b: usize) -> Option<f64> {
        let (na, nb) = (&self.fluid[a].name, &self.fluid[b].name);
        self.surface_tension
            .get(&format!("{na}-{nb}"))
            .or_else(|| self.surface_tension.get(&format!("{nb}-{na}")))
            .copied()
    }

    /// Checks every value; the message names the key and what is allowed.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_case_table()?;
        self.validate_time_step()?;
        self.validate_boundaries()?;
        self.validate_resolution()?;
        self.validate_numerics()?;
        self.validate_fluids()?;
        self.validate_initial()?;
        self.validate_regions()?;
        self.validate_geometry()?;
        Ok(())
    }

    /// The `[case]` table: dimension, end time, output and checkpoint intervals.
    fn validate_case_table(&self) -> Result<(), String> {
        let d = self.case.dim;
        if d != 2 && d != 3 {
            return Err(format!("key `case.dim`: must be 2 or 3 (got {d})"));
        }
        positive("case.end_time", self.case.end_time)?;
        if let Some(v) = self.case.frame_interval
            && !(v >= 0.0 && v.is_finite())
        {
            return Err(format!("key `case.frame_interval`: must be ≥ 0 (got {v})"));
        }
        if let Some(v) = self.case.history_interval {
            positive("case.history_interval", v)?;
        }
        for (key, v) in [
            ("case.checkpoint_interval", self.case.checkpoint_interval),
            (
                "case.checkpoint_wall_interval",
                self.case.checkpoint_wall_interval,
            ),
        ] {
            if let Some(v) = v
                && !(v >= 0.0 && v.is_finite())
            {
                return Err(format!("key `{key}`: must be ≥ 0 and finite (got {v})"));
            }
        }
        if self.case.checkpoints_kept == Some(0) {
            return Err("key `case.checkpoints_kept`: must be at least 1 (got 0)".into());
        }
        Ok(())
    }

    /// The time-step keys of `[numerics]`: a fixed step, the density bound and the step floor.
    fn validate_time_step(&self) -> Result<(), String> {
        if let Some(v) = self.numerics.fixed_dt {
            positive("numerics.fixed_dt", v)?;
            if v > self.case.end_time {
                return Err(format!(
                    "key `numerics.fixed_dt`: {v:e} s is longer than `case.end_time` ({:e} s)",
                    self.case.end_time
                ));
            }
        }
        if let Some(b) = self.numerics.density_bound
            && !(b > 0.0 && b < 1.0)
        {
            return Err(format!(
                "key `numerics.density_bound`: must lie in (0, 1) (a relative deviation of the density; got {b})"
            ));
        }
        if let Some(f) = self.numerics.dt_floor
            && !(f > 0.0 && f < 1.0)
        {
            return Err(format!(
                "key `numerics.dt_floor`: must lie in (0, 1) (a fraction of the first time step; got {f})"
            ));
        }
        Ok(())
    }

    /// The `[domain]`, `[[wall]]`, `[[open]]` tables and symmetry planes: every non-periodic face closed, the wall repulsion in range.
    fn validate_boundaries(&self) -> Result<(), String> {
        let d = self.case.dim;
        vec_len("domain.lo", &self.domain.lo, d)?;
        vec_len("domain.hi", &self.domain.hi, d)?;
        for k in 0..d {
            if !(self.domain.hi[k] > self.domain.lo[k])
                || !self.domain.lo[k].is_finite()
                || !self.domain.hi[k].is_finite()
            {
                return Err(format!(
                    "key `domain.hi`: must exceed `domain.lo` on every axis (axis {k}: lo {} hi {})",
                    self.domain.lo[k], self.domain.hi[k]
                ));
            }
        }
        if let Some(p) = &self.domain.periodic
            && p.len() != d
        {
            return Err(format!(
                "key `domain.periodic`: needs {d} entries (one per axis), got {}",
                p.len()
            ));
        }
        for (i, w) in self.wall.iter().enumerate() {
            let names: Vec<&str> = self.fluid.iter().map(|f| f.name.as_str()).collect();
            w.validate(i, d, &names)?;
            if let Some(c) = &w.center
                && let Some(k) =
                    (0..d).find(|&k| !(c[k] >= self.domain.lo[k] && c[k] <= self.domain.hi[k]))
            {
                return Err(format!(
                    "key `wall[{i}].center`: the ball's centre must lie in the domain (axis {k}: {} outside {} … {})",
                    c[k], self.domain.lo[k], self.domain.hi[k]
                ));
            }
            if let Some((a, up)) = w.face() {
                if let Some(j) = self.wall[..i]
                    .iter()
                    .position(|o| o.face() == Some((a, up)))
                {
                    return Err(format!(
                        "key `wall[{i}].face`: the face {:?} already has `wall[{j}]`",
                        w.face.as_deref().unwrap_or("")
                    ));
                }
                if self.domain.periodic.as_ref().is_some_and(|p| p[a]) {
                    return Err(format!(
                        "key `wall[{i}].face`: axis {a} is periodic (`domain.periodic`); a wall needs a non-periodic axis"
                    ));
                }
            }
        }
        let sym = self.domain.symmetry.as_deref().unwrap_or_default();
        for (i, f) in sym.iter().enumerate() {
            let Some((a, up)) = parse_face(f).filter(|(a, _)| *a < d) else {
                return Err(format!(
                    "key `domain.symmetry`: entry {i} must name a face \"x-\" … \"{}+\" (got {f:?})",
                    ["x", "y", "z"][d - 1]
                ));
            };
            if sym[..i].iter().any(|g| parse_face(g) == Some((a, up))) {
                return Err(format!(
                    "key `domain.symmetry`: the face {f:?} is listed twice"
                ));
            }
            if self.domain.periodic.as_ref().is_some_and(|p| p[a]) {
                return Err(format!(
                    "key `domain.symmetry`: axis {a} of the face {f:?} is periodic (`domain.periodic`)"
                ));
            }
            if let Some(j) = self.wall.iter().position(|w| w.face() == Some((a, up))) {
                return Err(format!(
                    "key `domain.symmetry`: the face {f:?} already has `wall[{j}]`"
                ));
            }
        }
        if self.wall.len() > crate::particles::MAX_WALLS {
            return Err(format!(
                "table `[[wall]]`: at most {} walls are supported (got {})",
                crate::particles::MAX_WALLS,
                self.wall.len()
            ));
        }
        if self.open.len() > 64 {
            return Err(format!(
                "table `[[open]]`: at most 64 open boundaries are supported (got {})",
                self.open.len()
            ));
        }
        for (i, o) in self.open.iter().enumerate() {
            o.validate(i, self)?;
        }
        let periodic = self.periodic();
        for a in 0..d {
            if periodic[a] {
                continue;
            }
            for up in [false, true] {
                if !self.wall.iter().any(|w| w.face() == Some((a, up)))
                    && !self.symmetry_faces().contains(&(a, up))
                    && !self
                        .open
                        .iter()
                        .any(|o| parse_face(&o.face) == Some((a, up)))
                {
                    let face = format!("{}{}", ["x", "y", "z"][a], if up { '+' } else { '-' });
                    return Err(format!(
                        "key `domain.periodic`: axis {a} is not periodic but the face {face:?} has no boundary; add [[wall]] with face = {face:?}, add [[open]], list it in `domain.symmetry` or make the axis periodic"
                    ));
                }
            }
        }
        if let Some(v) = nu_check(self.numerics.wall_repulsion_distance, 0.0, 1.0) {
            return Err(format!(
                "key `numerics.wall_repulsion_distance`: allowed 0 … 1 (units of dx; got {v})"
            ));
        }
        if let Some(v) = nu_check(self.numerics.wall_repulsion_strength, 0.0, 100.0) {
            return Err(format!(
                "key `numerics.wall_repulsion_strength`: allowed 0 … 100 (got {v})"
            ));
        }
        Ok(())
    }

    /// The `[resolution]` table: `dx` or `particles_per_diameter`.
    fn validate_resolution(&self) -> Result<(), String> {
        let d = self.case.dim;
        match (self.resolution.dx, self.resolution.particles_per_diameter) {
            (Some(_), Some(_)) => {
                return Err(
                    "table `resolution`: give either `dx` or `particles_per_diameter`, not both"
                        .into(),
                );
            }
            (None, None) => {
                return Err("table `resolution`: give `dx` [m] or `particles_per_diameter`".into());
            }
            (Some(dx), None) => positive("resolution.dx", dx)?,
            (None, Some(n)) => {
                positive("resolution.particles_per_diameter", n)?;
                if self.smallest_diameter().is_none() {
                    return Err("key `resolution.particles_per_diameter`: needs a sphere region to measure the diameter; give `resolution.dx` instead".into());
                }
            }
        }
        {
            let dx = self.dx();
            let cells: f64 = (0..d)
                .map(|k| (self.domain.hi[k] - self.domain.lo[k]) / dx)
                .product();
            let key = if self.resolution.dx.is_some() {
                "resolution.dx"
            } else {
                "resolution.particles_per_diameter"
            };
            if !(cells <= 2e9) {
                return Err(format!(
                    "key `{key}`: the domain would hold about {cells:.2e} particles (dx = {dx:e} m), more than the 2e9 a run can index"
                ));
            }
            if let Some(dd) = self.smallest_diameter()
                && dd / dx < 2.0
            {
                return Err(format!(
                    "key `{key}`: the smallest drop (diameter {dd:e} m) would be {:.2} particles across; at least 2 are needed (10 or more to resolve its surface tension)",
                    dd / dx
                ));
            }
        }
        Ok(())
    }

    /// The `[numerics]` table's other keys.
    fn validate_numerics(&self) -> Result<(), String> {
        let d = self.case.dim;
        let nu = &self.numerics;
        if let Some(v) = nu.h_over_dx
            && !(0.8..=3.0).contains(&v)
        {
            return Err(format!(
                "key `numerics.h_over_dx`: allowed 0.8 … 3.0 (got {v})"
            ));
        }
        if let Some(v) = nu.cfl
            && !(v > 0.0 && v <= 1.0)
        {
            return Err(format!("key `numerics.cfl`: allowed (0, 1] (got {v})"));
        }
        if let Some(v) = nu.skin
            && !(0.0..=1.0).contains(&v)
        {
            return Err(format!(
                "key `numerics.skin`: allowed 0 … 1 (fraction of the kernel support; got {v})"
            ));
        }
        if let Some(v) = nu.background_pressure
            && !(v >= 0.0 && v.is_finite())
        {
            return Err(format!(
                "key `numerics.background_pressure`: must be ≥ 0 (got {v})"
            ));
        }
        if let Some(v) = nu.density_diffusion
            && !(0.0..=1.0).contains(&v)
        {
            return Err(format!(
                "key `numerics.density_diffusion`: allowed 0 … 1 (δ of the δ-SPH term; got {v})"
            ));
        }
        if nu.density_diffusion.is_some()
            && !nu.density.is_some_and(|d| d.continuity())
            && self.refinement.is_none()
        {
            return Err(
                "key `numerics.density_diffusion`: only used with `numerics.density = \"continuity\"` or \"continuity-gas\""
                    .into(),
            );
        }
        if nu.interface_diffusion == Some(true) && !self.density_form().continuity() {
            return Err(
                "key `numerics.interface_diffusion`: only used with a continuity density (`numerics.density = \"continuity\"` or \"continuity-gas\"); this case's density is summed"
                    .into(),
            );
        }
        if let Some(k) = nu.interface_relaxation {
            if !(0.0..=1.0e4).contains(&k) {
                return Err(format!(
                    "key `numerics.interface_relaxation`: allowed 0 (off) … 1e4 (the relaxation time in h/c; got {k})"
                ));
            }
            if !self.density_form().continuity() {
                return Err(
                    "key `numerics.interface_relaxation`: only used with a continuity density (`numerics.density = \"continuity\"` or \"continuity-gas\"); this case's density is summed"
                        .into(),
                );
            }
            if k > 0.0 && nu.interface_diffusion == Some(true) {
                return Err(
                    "key `numerics.interface_relaxation`: not with `numerics.interface_diffusion = true` (both set the density next to another fluid; choose one)"
                        .into(),
                );
            }
        }
        if let Some(v) = nu.shifting
            && !(0.0..=20.0).contains(&v)
        {
            return Err(format!("key `numerics.shifting`: allowed 0 … 20 (got {v})"));
        }
        if nu.interface_density == Some(crate::physics::density::InterfaceDensity::Partition)
            && (self.density_form() != crate::physics::DensityForm::ContinuityGas
                || self.refinement.is_some())
        {
            return Err(
                "key `numerics.interface_density`: \"partition\" needs `numerics.density = \"continuity-gas\"` (a summed liquid next to a continued gas) and one resolution level"
                    .into(),
            );
        }
        if nu.interface_shifting == Some(crate::physics::shifting::InterfaceShifting::GasFull)
            && !self.continuity_density()
        {
            return Err(
                "key `numerics.interface_shifting`: \"gas-full\" needs a gas density by the continuity equation (`numerics.density = \"continuity\"` or \"continuity-gas\"); a summed density reads the particles' arrangement itself"
                    .into(),
            );
        }
        if let Some(v) = nu.velocity_scale {
            positive("numerics.velocity_scale", v)?;
        }
        if let Some(v) = nu.max_dt {
            positive("numerics.max_dt", v)?;
        }
        if let Some(g) = &nu.body_force {
            vec_len("numerics.body_force", g, d)?;
        }
        Ok(())
    }

    /// The `[[fluid]]` tables and `[surface_tension]`.
    fn validate_fluids(&self) -> Result<(), String> {
        if self.fluid.is_empty() {
            return Err("table `[[fluid]]`: at least one fluid is needed".into());
        }
        if self.fluid.len() > crate::particles::MAX_PHASES {
            return Err(format!(
                "table `[[fluid]]`: at most {} fluids are supported (got {})",
                crate::particles::MAX_PHASES,
                self.fluid.len()
            ));
        }
        for (i, f) in self.fluid.iter().enumerate() {
            if f.name.is_empty() || f.name.contains('-') {
                return Err(format!(
                    "key `fluid[{i}].name`: must be non-empty and without '-' (got {:?})",
                    f.name
                ));
            }
            if self.fluid[..i].iter().any(|g| g.name == f.name) {
                return Err(format!(
                    "key `fluid[{i}].name`: the name {:?} is used twice",
                    f.name
                ));
            }
            check_density(i, f.density)?;
            if !(0.0..=1e6).contains(&f.viscosity) {
                return Err(format!(
                    "key `fluid[{i}].viscosity`: allowed 0 … 1e6 Pa s (got {})",
                    f.viscosity
                ));
            }
            if let Some(g) = f.gamma
                && !(1.0..=10.0).contains(&g)
            {
                return Err(format!("key `fluid[{i}].gamma`: allowed 1 … 10 (got {g})"));
            }
            if let Some(c) = f.sound_speed
                && !(c > 0.0 && c <= 1e8)
            {
                return Err(format!(
                    "key `fluid[{i}].sound_speed`: allowed (0, 1e8] m/s (got {c})"
                ));
            }
        }
        for (key, &s) in &self.surface_tension {
            let parts: Vec<&str> = key.split('-').collect();
            let ok = parts.len() == 2
                && parts.iter().all(|p| self.fluid_index(p).is_some())
                && parts[0] != parts[1];
            if !ok {
                let names: Vec<&str> = self.fluid.iter().map(|f| f.name.as_str()).collect();
                return Err(format!(
                    "key `surface_tension.{key}`: must name two different fluids as \"a-b\" (fluids: {})",
                    names.join(", ")
                ));
            }
            if !(0.0..=1e3).contains(&s) {
                return Err(format!(
                    "key `surface_tension.{key}`: allowed 0 … 1e3 N/m (got {s})"
                ));
            }
        }
        Ok(())
    }

    /// The `[initial]` table: background fluid, velocity, load.
    fn validate_initial(&self) -> Result<(), String> {
        let d = self.case.dim;
        if self.fluid_index(&self.initial.fluid).is_none() {
            return Err(format!(
                "key `initial.fluid`: unknown fluid {:?} (fluids: {})",
                self.initial.fluid,
                self.fluid_names()
            ));
        }
        if let Some(v) = &self.initial.velocity {
            vec_len("initial.velocity", v, d)?;
        }
        match (self.initial.load_time, &self.initial.load_velocity) {
            (Some(t), Some(v)) => {
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(format!("key `initial.load_time`: must be ≥ 0 s (got {t})"));
                }
                vec_len("initial.load_velocity", v, d)?;
            }
            (None, None) => {}
            _ => {
                return Err(
                    "key `initial.load_time`: `load_time` and `load_velocity` go together".into(),
                );
            }
        }
        if let Some(k) = self.initial.load_below_ke {
            if self.initial.load_time.is_none() {
                return Err("key `initial.load_below_ke`: needs `initial.load_time`".into());
            }
            positive("initial.load_below_ke", k)?;
        }
        if let Some(VelocityField::TaylorGreen { amplitude }) = &self.initial.field {
            if !amplitude.is_finite() {
                return Err("key `initial.field.amplitude`: must be finite".into());
            }
            if ((self.domain.hi[0] - self.domain.lo[0]) - (self.domain.hi[1] - self.domain.lo[1]))
                .abs()
                > 1e-9 * (self.domain.hi[0] - self.domain.lo[0])
            {
                return Err(
                    "key `initial.field`: taylor-green needs a domain square in x and y".into(),
                );
            }
        }
        Ok(())
    }

    /// The `[[region]]` tables and `[refinement]`.
    fn validate_regions(&self) -> Result<(), String> {
        let d = self.case.dim;
        for (i, r) in self.region.iter().enumerate() {
            if self.fluid_index(&r.fluid).is_none() {
                return Err(format!(
                    "key `region[{i}].fluid`: unknown fluid {:?} (fluids: {})",
                    r.fluid,
                    self.fluid_names()
                ));
            }
            r.validate(i, d, &self.domain)?;
        }
        if let Some(r) = &self.refinement {
            r.validate(self)?;
        }
        Ok(())
    }

    /// The resolution against the geometry: particles across the smallest sphere and along each axis, two kernel supports per axis.
    fn validate_geometry(&self) -> Result<(), String> {
        let d = self.case.dim;
        let dx = self.dx();
        if let Some(dmin) = self.smallest_diameter()
            && dmin / dx < 8.0
        {
            return Err(format!(
                "table `resolution`: dx = {dx:e} m gives only {:.1} particles across the smallest sphere (diameter {dmin:e} m); at least 8 are needed",
                dmin / dx
            ));
        }
        let hf = self.h_over_dx();
        let support = self.kernel().support_factor() * hf * dx;
        for k in 0..d {
            let l = self.domain.hi[k] - self.domain.lo[k];
            if l < 2.0 * support * (1.0 + self.numerics.skin.unwrap_or(defaults::SKIN)) {
                return Err(format!(
                    "table `domain`: axis {k} is {l:e} m long, shorter than two kernel supports ({:e} m) at dx = {dx:e} m",
                    2.0 * support
                ));
            }
            if l / dx > 1e5 {
                return Err(format!(
                    "table `resolution`: dx = {dx:e} m gives {:.0} particles along axis {k} (limit 1e5)",
                    l / dx
                ));
            }
        }
        Ok(())
    }

    /// Which axes are periodic: as given, else those without face walls
    /// and symmetry planes.
    pub fn periodic(&self) -> Vec<bool> {
        let d = self.case.dim;
        let sym = self.symmetry_faces();
        match &self.domain.periodic {
            Some(p) => p.clone(),
            None => (0..d)
                .map(|a| {
                    !self.wall.iter().any(|w| w.face().is_some_and(|f| f.0 == a))
                        && !sym.iter().any(|f| f.0 == a)
                        && !self
                            .open
                            .iter()
                            .any(|o| parse_face(&o.face).is_some_and(|f| f.0 == a))
                })
                .collect(),
        }
    }

    /// (axis, upper) of every symmetry plane.
    pub fn symmetry_faces(&self) -> Vec<(usize, bool)> {
        self.domain
            .symmetry
            .as_deref()
            .unwrap_or_default()
            .iter()
            .filter_map(|f| parse_face(f))
            .collect()
    }

    fn fluid_names(&self) -> String {
        self.fluid
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    pub fn kernel(&self) -> KernelKind {
        self.numerics.kernel.unwrap_or(KernelKind::Wendland)
    }

    /// The values a resolved case derives (sound speeds, background
    /// pressure, velocity scale) must be finite and positive; the message
    /// names the keys they come from.
    pub fn check_derived(&self) -> Result<(), String> {
        let n = &self.numerics;
        for (key, v) in [
            ("numerics.background_pressure", n.background_pressure),
            ("numerics.velocity_scale", n.velocity_scale),
        ] {
            if let Some(v) = v
                && !(v >= 0.0 && v.is_finite())
            {
                return Err(format!(
                    "key `{key}`: derived as {v} from the fluids, velocities and sizes: give it, or values in a physical range"
                ));
            }
        }
        for (i, f) in self.fluid.iter().enumerate() {
            if let Some(c) = f.sound_speed
                && !(c > 0.0 && c.is_finite())
            {
                return Err(format!(
                    "key `fluid[{i}].sound_speed`: derived as {c} m/s from the velocity and pressure scales: give it, or values in a physical range"
                ));
            }
        }
        Ok(())
    }

    /// Physical sanity warnings for a resolved case: a drop resolved by
    /// too few particles, more steps than a run can take, outputs denser
    /// than the time step. (Refusals are in [`Case::validate`].)
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        // a sphere cut by a face that is not a symmetry plane loses the part
        // outside (the stamp does not wrap a periodic face): on purpose for
        // a drop sitting on a wall, by mistake otherwise
        let dom = &self.domain;
        let sym = dom.symmetry.as_deref().unwrap_or_default();
        for (i, r) in self.region.iter().enumerate() {
            let (Some(center), Some(radius)) = (&r.center, r.radius) else {
                continue;
            };
            for k in 0..center.len().min(dom.lo.len()) {
                for (upper, dist) in [
                    (false, center[k] - dom.lo[k]),
                    (true, dom.hi[k] - center[k]),
                ] {
                    let mirrored = sym.iter().any(|f| parse_face(f) == Some((k, upper)));
                    if dist < radius && !mirrored {
                        w.push(format!(
                            "`region[{i}]`: the sphere (radius {radius}) is cut by the domain's face {}{} (its centre {dist} from it) and loses the part beyond it; move it inside or make that face a symmetry plane if that is not meant",
                            ["x", "y", "z"][k],
                            if upper { "+" } else { "-" }
                        ));
                    }
                }
            }
        }
        // a planar drop at We ≈ 10 flattens to about 3 d0 across: in a
        // channel 4 d0 across the early drag was a third too high and the
        // air in the gaps cavitated (6 d0: +6 %; docs/verification.md,
        // stop 46)
        if let Some(dr) = &self.droplet
            && self.case.dim == 2
            && dr.height() < 6.0
        {
            w.push(format!(
                "`droplet.channel_height` = {} d0: a planar drop near We 10 flattens to about 3 d0 across, and in a channel under 6 d0 the blockage raises its drag (by a third at 4 d0) and the air squeezed past it may cavitate and stop the run; 8 d0 is the default",
                dr.height()
            ));
        }
        let dx = self.dx();
        if let Some(d) = self.smallest_diameter() {
            let ppd = d / dx;
            if ppd < 10.0 {
                w.push(format!(
                    "the smallest drop is {ppd:.1} particles across (`resolution`): below 10 its curvature and surface tension are poorly resolved (the paper uses 30–60 in 2D)"
                ));
            }
        }
        let c = self
            .fluid
            .iter()
            .filter_map(|f| f.sound_speed)
            .fold(0.0, f64::max);
        let h = dx * self.h_over_dx();
        let cfl = self.numerics.cfl.unwrap_or(defaults::CFL);
        if c > 0.0 {
            let dt = cfl * h / c;
            if let Some(f) = self.numerics.fixed_dt
                && f > dt
            {
                w.push(format!(
                    "`numerics.fixed_dt` = {f:e} s exceeds the acoustic limit CFL h/c = {dt:.2e} s: the run will likely become unstable"
                ));
            }
            let dt = self.numerics.fixed_dt.unwrap_or(dt);
            let steps = self.case.end_time / dt;
            if steps > 1e8 {
                w.push(format!(
                    "`case.end_time` = {:e} s is about {steps:.1e} acoustic steps of {dt:.2e} s: far more than a run can take",
                    self.case.end_time
                ));
            }
            if let Some(hi) = self.case.history_interval
                && hi < dt
            {
                w.push(format!(
                    "`case.history_interval` = {hi:e} s is shorter than the time step ({dt:.2e} s): a row every step"
                ));
            }
            if let Some(fi) = self.case.frame_interval
                && fi > 0.0
                && fi < 10.0 * dt
            {
                w.push(format!(
                    "`case.frame_interval` = {fi:e} s is under ten time steps ({dt:.2e} s each): the frames will dominate the run time and disk"
                ));
            }
        }
        if self.density_form() == crate::physics::DensityForm::Continuity
            && self.case.dim == 3
            && self.fluid.len() > 1
        {
            w.push(
                "`numerics.density` = \"continuity\" advances the liquid's density by continuity too, which is not verified on a 3D drop in a gas stream (before the diffusion kept off interfaces it let the drop's breathing grow to ±18 % by 0.5 t*); with more than one fluid the default in 3D is \"continuity-gas\" (docs/multi-resolution.md, stop 28)"
                    .into(),
            );
        }
        if let Some(fi) = self.case.frame_interval
            && fi > 0.0
            && self.case.end_time / fi > 10_000.0
        {
            w.push(format!(
                "`case.frame_interval` gives {:.0} frames",
                self.case.end_time / fi
            ));
        }
        w
    }

    /// The density form: asked for, or the default: with `[refinement]`
    /// the continuity density, in the gas only where there is more than
    /// one fluid; in 3D with more than one fluid also without levels
    /// `continuity-gas` (the summed gas density next to a deforming drop
    /// doubled its drag at 8 per d0, docs/results/3d-fuel-we10-ablation);
    /// else summation (`physics::density`).
    pub fn density_form(&self) -> crate::physics::DensityForm {
        use crate::physics::DensityForm;
        let default = match (self.refinement.is_some(), self.fluid.len(), self.case.dim) {
            (false, 0 | 1, _) | (false, _, 1 | 2) => DensityForm::Summation,
            (true, 1, _) => DensityForm::Continuity,
            _ => DensityForm::ContinuityGas,
        };
        self.numerics.density.unwrap_or(default)
    }

    /// Whether this case has no `numerics.density` and a default other
    /// than summation: a case.toml written before stop 29 (a 3D run with
    /// several fluids), which then ran with summation.
    pub fn summed_before_continuity_gas(&self) -> bool {
        self.numerics.density.is_none()
            && self.density_form() != crate::physics::DensityForm::Summation
    }

    /// Whether `numerics.csf_balance` applies: two fluids with a surface
    /// tension (`physics::surface::balance`).
    pub fn csf_balance_applies(&self) -> bool {
        self.fluid.len() == 2 && self.sigma(0, 1).is_some_and(|s| s > 0.0)
    }

    /// Whether any pair of fluids has a surface tension.
    pub fn has_surface_tension(&self) -> bool {
        let n = self.fluid.len();
        (0..n).any(|a| (a + 1..n).any(|b| self.sigma(a, b).is_some_and(|s| s > 0.0)))
    }

    /// Whether this case has no `numerics.csf_balance` where it applies: a
    /// case.toml written before stop 38, which then ran without it.
    pub fn unbalanced_before_csf_balance(&self) -> bool {
        self.numerics.csf_balance.is_none() && self.csf_balance_applies()
    }

    /// Whether `numerics.interface_relaxation` applies: a continuity
    /// density where more than one fluid is, without
    /// `numerics.interface_diffusion = true`.
    pub fn interface_relaxation_applies(&self) -> bool {
        self.continuity_density()
            && self.fluid.len() > 1
            && self.numerics.interface_diffusion != Some(true)
    }

    /// Whether this case has no `numerics.interface_relaxation` where it
    /// applies: a case.toml written before stop 41, which then ran
    /// without it.
    pub fn unrelaxed_before_interface_relaxation(&self) -> bool {
        self.numerics.interface_relaxation.is_none() && self.interface_relaxation_applies()
    }

    /// Whether any fluid's density follows the continuity equation.
    pub fn continuity_density(&self) -> bool {
        self.density_form().continuity()
    }

    /// Diameter of the smallest sphere region.
    pub fn smallest_diameter(&self) -> Option<f64> {
        self.region
            .iter()
            .filter(|r| r.shape == ShapeKind::Sphere)
            .filter_map(|r| r.radius.map(|x| 2.0 * x))
            .reduce(f64::min)
    }

    /// The particle spacing.
    pub fn dx(&self) -> f64 {
        match (self.resolution.dx, self.resolution.particles_per_diameter) {
            (Some(dx), _) => dx,
            (None, Some(n)) => self.smallest_diameter().unwrap_or(1.0) / n,
            _ => 1.0,
        }
    }

    /// The case with every default applied ([`resolved`]).
    pub fn resolve(&self) -> Resolved {
        Resolved::of(self)
    }

    /// h / dx: as asked, else the kernel's.
    pub fn h_over_dx(&self) -> f64 {
        self.numerics
            .h_over_dx
            .unwrap_or(self.kernel().default_h_over_dx())
    }

    /// The resolved case as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self)
            .unwrap_or_else(|e| format!("# could not serialise the case: {e}\n"))
    }
}

/// `Some(v)` when an optional value lies outside lo..=hi (or is NaN).
fn nu_check(v: Option<f64>, lo: f64, hi: f64) -> Option<f64> {
    v.filter(|x| !(*x >= lo && *x <= hi))
}

/// The range a fluid's density must lie in (also checked by the droplet
/// expansion, which needs t* before the case is validated).
pub(crate) fn check_density(i: usize, rho: f64) -> Result<(), String> {
    if (1e-6..=1e6).contains(&rho) {
        Ok(())
    } else {
        Err(format!(
            "key `fluid[{i}].density`: allowed 1e-6 … 1e6 kg/m³ (got {rho})"
        ))
    }
}

fn positive(key: &str, v: f64) -> Result<(), String> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(format!("key `{key}`: must be a positive number (got {v})"))
    }
}

fn vec_len(key: &str, v: &[f64], d: usize) -> Result<(), String> {
    if v.len() != d {
        return Err(format!(
            "key `{key}`: needs {d} components for a {d}D case (got {})",
            v.len()
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("key `{key}`: components must be finite"));
    }
    Ok(())
}

/// Applies `a.b.0.c=value` to a TOML table. The value is read as TOML
/// (number, boolean, array, quoted string) or else taken as a bare string.
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), String> {
    let (path, raw) = spec.split_once('=').ok_or("expected key=value")?;
    let path: Vec<&str> = path.trim().split('.').collect();
    if path.iter().any(|p| p.is_empty()) {
        return Err("empty key segment".into());
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {}", raw.trim())) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.trim().into())),
        Err(_) => toml::Value::String(raw.trim().into()),
    };
    if path.len() == 1 {
        table.insert(path[0].to_string(), value);
        return Ok(());
    }
    // missing tables are created; unknown keys are refused later by the schema
    let mut cur: &mut toml::Value = table
        .entry(path[0])
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for (depth, seg) in path[1..].iter().enumerate() {
        let last = depth == path.len() - 2;
        let next: &mut toml::Value = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(seg.to_string(), value);
                    return Ok(());
                }
                t.entry(*seg)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = seg.parse().map_err(|_| {
                    format!(
                        "`{seg}` is not an index of the array `{}`",
                        path[..=depth].join(".")
                    )
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    format!(
                        "index {idx} out of range for `{}` ({len} entries)",
                        path[..=depth].join(".")
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(format!(
                    "`{}` is not a table or array",
                    path[..=depth].join(".")
                ));
            }
        };
        cur = next;
    }
    Ok(())
}
