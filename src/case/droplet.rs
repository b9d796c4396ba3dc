//! The droplet experiment as a case type (the paper's "Numerical Setup").
//!
//! A `[droplet]` table describes the experiment in its own terms; before
//! the case is read, [`expand`] writes the channel it implies into the
//! case's tables, so the resolved `case.toml` shows every particle source
//! explicitly:
//!
//! * the square channel, `channel_height` × `channel_length` in units of
//!   d0 (default 8.3 and 33.3, the paper's), an inlet at x = 0 with `u0`, an
//!   outlet at the far end at the background pressure, walls in y (and z)
//!   that move with the inflow;
//! * the stamp: a sphere of the liquid, diameter d0, centred at `position`
//!   d0 downstream of the inlet and on the channel axis: the lattice
//!   particles nearest its centre become liquid with the liquid's mass, as
//!   many as fill its volume exactly (`exact_volume`: the particles inside
//!   the sphere would be 3.5 % too many for a 2D drop of 16 particles
//!   centred on a cell corner, 4 % too few centred on a particle); an
//!   optional inclusion of a
//!   second liquid, volume fraction φ (diameter φ^(1/3) d0; in 2D area fraction, φ^(1/2) d0), centred or
//!   displaced downstream, upstream, +y or −y by `offset` (default: its
//!   surface two particle spacings inside the drop's surface);
//! * relaxation and the sudden load: air and walls at rest until
//!   `relax_time` (default one t*), during which the stamped drop relaxes
//!   to a steady sphere; then all the air, the inlet and the walls jump to
//!   u0 at once (`initial.load_time`). Setting only the inlet and walls in
//!   motion instead (tried first) sends a pressure wave ρ_g c u0 = 10 ρ_g
//!   u0² down the channel, ten times the background pressure: the gas went
//!   tensile-unstable behind it.
//!   (The paper first settles the air flow and then stops it; starting the
//!   air at rest on its lattice is the same state.)
//! * `symmetry = "half"` (2D: the plane y = H/2; 3D: z = H/2, which keeps
//!   the x–y observation plane whole) or `"quarter"` (3D: y and z) runs a
//!   part of the channel with symmetry planes through the drop.
//!
//! * `levels = 2 … 4` (issue 20): the gas at 2, 4, 8 spacings away from
//!   the drop, in boxes around `fine_region` ([`refinement_table`]); the
//!   channel's extents are rounded to the coarsest lattice. The gas then
//!   takes the continuity density and the liquid keeps (4)
//!   (`numerics.density = "continuity-gas"`, the default with levels and
//!   two fluids, and for every 3D drop; `physics::density`).
//!   `follow = true` moves the boxes with the drop along the stream
//!   (`refinement.follow = "x"`, [`crate::refine`]; `fine_region` then
//!   defaults to [`FOLLOW_FINE_REGION`]); a box that reaches the channel's
//!   walls stays fixed, lengthened downstream by `drift`, and the finer
//!   ones follow inside it.
//!
//! Any of `[domain]`, `[[wall]]`, `[[open]]`, `[[region]]`, `[resolution]`,
//! `[initial]`, `[refinement]` and `case.end_time` given explicitly is kept
//! (a custom channel); the others are generated.

use serde::{Deserialize, Serialize};

/// The `[droplet]` table.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DropletSpec {
    /// The drop's fluid.
    pub liquid: String,
    /// The surrounding gas (fills the channel).
    pub gas: String,
    /// Initial drop diameter [m].
    pub d0: f64,
    /// Inflow velocity [m/s] after the load.
    pub u0: f64,
    /// Channel height (and width in 3D) in units of d0 (default 8.3).
    #[serde(default)]
    pub channel_height: Option<f64>,
    /// Channel length in units of d0 (default 33.3).
    #[serde(default)]
    pub channel_length: Option<f64>,
    /// Distance of the drop's centre from the inlet, in d0 (default: half
    /// the channel height, capped at a third of the length).
    #[serde(default)]
    pub position: Option<f64>,
    /// Particles per initial diameter (default 16).
    #[serde(default)]
    pub resolution: Option<f64>,
    /// Time [s] the drop relaxes with air and walls at rest before the
    /// load (default one t*).
    #[serde(default)]
    pub relax_time: Option<f64>,
    /// End the relaxation early, as soon as the drop's kinetic energy,
    /// having risen above this fraction of its surface energy σ π d0²
    /// (2D: σ π d0), falls below it again; `relax_time` is then the longest
    /// relaxation (default: none). `case.end_time` stays relax_time +
    /// load_duration t*, so an early load is followed for longer.
    #[serde(default)]
    pub relax_ke: Option<f64>,
    /// Simulated time after the load, in t* (default 3); sets
    /// `case.end_time` unless given.
    #[serde(default)]
    pub load_duration: Option<f64>,
    /// "none" (default), "half" or "quarter" (3D only).
    #[serde(default)]
    pub symmetry: Option<String>,
    #[serde(default)]
    pub inclusion: Option<Inclusion>,
    /// Resolution levels (1, the default: uniform; 2–4: the gas at 2, 4, 8
    /// spacings away from the drop; see [`refinement_table`]).
    #[serde(default)]
    pub levels: Option<usize>,
    /// With levels: where the liquid may go, in d0 from the drop's initial
    /// centre, `[upstream, downstream, across]` (default
    /// [`FINE_REGION`]); the box of level 0 holds it by the liquid's
    /// margin.
    #[serde(default)]
    pub fine_region: Option<Vec<f64>>,
    /// With levels: the part of each level's h ramp inside its region, 0
    /// to 1 (default [`super::refinement::RAMP_INSIDE`]; written to
    /// `refinement.ramp_inside`).
    #[serde(default)]
    pub ramp_inside: Option<f64>,
    /// With levels: the width of each level's h ramp in its smoothing
    /// lengths (default [`super::refinement::TRANSITION`]; written to
    /// `refinement.transition`).
    #[serde(default)]
    pub transition: Option<f64>,
    /// With levels: the boxes follow the drop along the stream (default
    /// false; written as `refinement.follow = "x"`, see [`crate::refine`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follow: Option<bool>,
    /// With `follow`: how far downstream, in d0, the following boxes may
    /// move inside the boxes that reach the channel's walls (those stay
    /// fixed and are lengthened by it; default [`DRIFT`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift: Option<f64>,
}

/// Default `droplet.fine_region`: the drop flattens against the flow (its
/// front stays within 0.5 d0 of the start for a few t*), drifts
/// downstream by about 0.6 d0 in 1 t* and 1.4 d0 in 1.6 t* (We 10, fuel,
/// `docs/results/3d-fuel-we10-convergence`), and widens to a cross-stream
/// extent of about 2 d0 before its rim tears.
pub const FINE_REGION: [f64; 3] = [0.6, 1.6, 1.2];

/// Default `droplet.fine_region` with `follow`: the box moves with the
/// drop's centroid, so downstream it needs only the drop's rear half
/// (d_str/2 ≤ 0.5 d0) and room for the particles its rim sheds.
pub const FOLLOW_FINE_REGION: [f64; 3] = [0.6, 0.8, 1.2];

/// Default `droplet.drift`: the drift of [`FINE_REGION`], 1.4 d0 in 1.6
/// t* (We 10, fuel).
pub const DRIFT: f64 = 1.4;

/// A second liquid inside the drop.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Inclusion {
    pub fluid: String,
    /// Volume fraction φ of the drop, 0 < φ < 1.
    pub phi: f64,
    /// "centre" (default), "downstream", "upstream", "+y" or "-y".
    #[serde(default)]
    pub placement: Option<String>,
    /// Distance [m] of the inclusion's centre from the drop's centre
    /// (default: R − r − 2 dx, its surface two spacings inside the drop's).
    #[serde(default)]
    pub offset: Option<f64>,
}

pub const PLACEMENTS: [&str; 5] = ["centre", "downstream", "upstream", "+y", "-y"];

impl DropletSpec {
    pub fn height(&self) -> f64 {
        self.channel_height.unwrap_or(8.3)
    }
    pub fn length(&self) -> f64 {
        self.channel_length.unwrap_or(33.3)
    }
    pub fn position(&self) -> f64 {
        self.position
            .unwrap_or((0.5 * self.height()).min(self.length() / 3.0))
    }
    pub fn ppd(&self) -> f64 {
        self.resolution.unwrap_or(16.0)
    }
    pub fn dx(&self) -> f64 {
        self.d0 / self.ppd()
    }
    pub fn levels(&self) -> usize {
        self.levels.unwrap_or(1)
    }
    pub fn fine_region(&self) -> [f64; 3] {
        match self.fine_region.as_deref() {
            Some([a, b, c]) => [*a, *b, *c],
            _ if self.follow == Some(true) => FOLLOW_FINE_REGION,
            _ => FINE_REGION,
        }
    }
    pub fn symmetry(&self) -> &str {
        self.symmetry.as_deref().unwrap_or("none")
    }
    /// Axes mirrored by the symmetry option (planes through the channel
    /// axis, at the lower face of the part simulated).
    pub fn mirrored_axes(&self, dim: usize) -> Vec<usize> {
        match (self.symmetry(), dim) {
            ("half", 2) => vec![1],
            ("half", _) => vec![2],
            ("quarter", _) => vec![1, 2],
            _ => vec![],
        }
    }
    /// Inclusion diameter [m]: φ^(1/dim) d0, so that φ is its volume (in
    /// 2D area) fraction.
    pub fn inclusion_diameter(&self, dim: usize) -> Option<f64> {
        self.inclusion
            .as_ref()
            .map(|i| i.phi.powf(1.0 / dim as f64) * self.d0)
    }
    /// Centre offset of the inclusion from the drop's centre (vector in d
    /// dimensions).
    pub fn inclusion_offset(&self, dim: usize) -> Vec<f64> {
        let mut off = vec![0.0; dim];
        let Some(inc) = &self.inclusion else {
            return off;
        };
        let r = 0.5 * self.d0;
        let ri = 0.5 * self.inclusion_diameter(dim).unwrap_or(0.0);
        let dist = inc.offset.unwrap_or((r - ri - 2.0 * self.dx()).max(0.0));
        match inc.placement.as_deref().unwrap_or("centre") {
            "downstream" => off[0] = dist,
            "upstream" => off[0] = -dist,
            "+y" => off[1] = dist,
            "-y" => off[1] = -dist,
            _ => {}
        }
        off
    }

    /// Checks the values; messages name the key.
    pub fn validate(&self, dim: usize, fluids: &[&str]) -> Result<(), String> {
        let known = |key: &str, name: &str| {
            if fluids.contains(&name) {
                Ok(())
            } else {
                Err(format!(
                    "key `droplet.{key}`: unknown fluid {name:?} (fluids: {})",
                    fluids.join(", ")
                ))
            }
        };
        known("liquid", &self.liquid)?;
        known("gas", &self.gas)?;
        if self.liquid == self.gas {
            return Err("key `droplet.liquid`: must differ from `droplet.gas`".into());
        }
        for (key, v) in [
            ("d0", Some(self.d0)),
            ("u0", Some(self.u0)),
            ("channel_height", self.channel_height),
            ("channel_length", self.channel_length),
            ("position", self.position),
            ("resolution", self.resolution),
            ("relax_time", self.relax_time),
            ("relax_ke", self.relax_ke),
            ("load_duration", self.load_duration),
        ] {
            if let Some(v) = v
                && !(v > 0.0 && v.is_finite())
            {
                return Err(format!(
                    "key `droplet.{key}`: must be a positive number (got {v})"
                ));
            }
        }
        if !(self.ppd() >= 8.0) {
            return Err(format!(
                "key `droplet.resolution`: at least 8 particles per diameter (got {})",
                self.ppd()
            ));
        }
        let (h, l, x) = (self.height(), self.length(), self.position());
        if h < 1.5 {
            return Err(format!(
                "key `droplet.channel_height`: the drop (1 d0) does not fit a channel {h} d0 high with room around it (at least 1.5 d0)"
            ));
        }
        if !(x - 0.5 >= 0.25 && x + 0.5 <= l - 0.25) {
            return Err(format!(
                "key `droplet.position`: the drop (centre {x} d0, diameter 1 d0) must lie inside the channel (length {l} d0) with 0.25 d0 to spare"
            ));
        }
        if !(1..=crate::physics::levels::MAX_LEVELS).contains(&self.levels()) {
            return Err(format!(
                "key `droplet.levels`: 1 (uniform) to {} (got {})",
                crate::physics::levels::MAX_LEVELS,
                self.levels()
            ));
        }
        if self.follow == Some(true) && self.levels() == 1 {
            return Err(
                "key `droplet.follow`: only used with `droplet.levels` of 2 or more".into(),
            );
        }
        if let Some(v) = self.drift {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "key `droplet.drift`: how far downstream the following boxes may move, in d0, at least 0 (got {v})"
                ));
            }
            if self.follow != Some(true) {
                return Err("key `droplet.drift`: only used with `droplet.follow = true`".into());
            }
        }
        if let Some(f) = &self.fine_region {
            if f.len() != 3 || f.iter().any(|v| !(v.is_finite() && *v >= 0.5)) {
                return Err(format!(
                    "key `droplet.fine_region`: [upstream, downstream, across] in d0, each at least 0.5 (the drop's radius; got {f:?})"
                ));
            }
            if self.levels() == 1 {
                return Err(
                    "key `droplet.fine_region`: only used with `droplet.levels` of 2 or more"
                        .into(),
                );
            }
        }
        for (key, v, ok, what) in [
            (
                "ramp_inside",
                self.ramp_inside,
                self.ramp_inside.is_some_and(|f| (0.0..=1.0).contains(&f)),
                "the part of each level's h ramp inside its region, 0 to 1",
            ),
            (
                "transition",
                self.transition,
                self.transition.is_some_and(|t| t >= 0.0 && t.is_finite()),
                "the width of each level's h ramp, ≥ 0 smoothing lengths",
            ),
        ] {
            let Some(v) = v else { continue };
            if !ok {
                return Err(format!("key `droplet.{key}`: {what} (got {v})"));
            }
            if self.levels() == 1 {
                return Err(format!(
                    "key `droplet.{key}`: only used with `droplet.levels` of 2 or more"
                ));
            }
        }
        let sym = self.symmetry();
        if !["none", "half", "quarter"].contains(&sym) {
            return Err(format!(
                "key `droplet.symmetry`: allowed \"none\", \"half\", \"quarter\" (got {sym:?})"
            ));
        }
        if sym == "quarter" && dim == 2 {
            return Err(
                "key `droplet.symmetry`: \"quarter\" needs a 3D case; use \"half\" in 2D".into(),
            );
        }
        if let Some(inc) = &self.inclusion {
            known("inclusion.fluid", &inc.fluid)?;
            if inc.fluid == self.liquid || inc.fluid == self.gas {
                return Err(
                    "key `droplet.inclusion.fluid`: must differ from the drop's liquid and the gas"
                        .into(),
                );
            }
            if !(inc.phi > 0.0 && inc.phi < 1.0) {
                return Err(format!(
                    "key `droplet.inclusion.phi`: the volume fraction must lie in (0, 1) (got {})",
                    inc.phi
                ));
            }
            let placement = inc.placement.as_deref().unwrap_or("centre");
            if !PLACEMENTS.contains(&placement) {
                return Err(format!(
                    "key `droplet.inclusion.placement`: allowed {} (got {placement:?})",
                    PLACEMENTS
                        .iter()
                        .map(|p| format!("{p:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            if placement.ends_with('y') && self.mirrored_axes(dim).contains(&1) {
                return Err(format!(
                    "key `droplet.inclusion.placement`: {placement:?} breaks the y-symmetry of `droplet.symmetry = {sym:?}`"
                ));
            }
            let (r, ri) = (
                0.5 * self.d0,
                0.5 * self.inclusion_diameter(dim).unwrap_or(0.0),
            );
            if let Some(o) = inc.offset
                && !(o >= 0.0 && o + ri <= r)
            {
                return Err(format!(
                    "key `droplet.inclusion.offset`: the inclusion (radius {ri:e} m) displaced by {o:e} m leaves the drop (radius {r:e} m)"
                ));
            }
            if 2.0 * ri < 8.0 * self.dx() {
                return Err(format!(
                    "key `droplet.resolution`: the inclusion (diameter {:e} m = {:.1} dx) needs at least 8 particles across; raise the resolution to {:.0}",
                    2.0 * ri,
                    2.0 * ri / self.dx(),
                    (8.0 * self.d0 / (2.0 * ri)).ceil()
                ));
            }
            if ri > r - self.dx() {
                return Err(format!(
                    "key `droplet.inclusion.phi`: the inclusion (diameter {:e} m) leaves less than one particle spacing of the drop around it at this resolution",
                    2.0 * ri
                ));
            }
        }
        Ok(())
    }
}

fn arr(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

fn table(pairs: Vec<(&str, toml::Value)>) -> toml::Value {
    let mut t = toml::Table::new();
    for (k, v) in pairs {
        t.insert(k.to_string(), v);
    }
    toml::Value::Table(t)
}

/// Writes the channel of a `[droplet]` table into the case's tables (those
/// not given); `t*` needs the fluids' densities. Errors name the key.
pub fn expand(t: &mut toml::Table) -> Result<(), String> {
    let Some(dv) = t.get("droplet").cloned() else {
        return Ok(());
    };
    let spec: DropletSpec = DropletSpec::deserialize(dv)
        .map_err(|e| format!("{}\nin `droplet`", e.to_string().trim_end()))?;
    let dim = t
        .get("case")
        .and_then(|c| c.get("dim"))
        .and_then(|d| d.as_integer())
        .unwrap_or(3) as usize;
    if dim != 2 && dim != 3 {
        return Err(format!("key `case.dim`: must be 2 or 3 (got {dim})"));
    }
    let fluids: Vec<(String, f64)> = t
        .get("fluid")
        .and_then(|f| f.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|f| {
                    Some((
                        f.get("name")?.as_str()?.to_string(),
                        f.get("density")
                            .and_then(|d| d.as_float().or(d.as_integer().map(|i| i as f64)))
                            .unwrap_or(1.0),
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    let names: Vec<&str> = fluids.iter().map(|f| f.0.as_str()).collect();
    spec.validate(dim, &names)?;
    // t* and We need the two densities and the tension between them
    for name in [&spec.liquid, &spec.gas] {
        if let Some((k, (_, rho))) = fluids.iter().enumerate().find(|(_, f)| &f.0 == name) {
            super::check_density(k, *rho)?;
        }
    }
    let st = t.get("surface_tension").and_then(|s| s.as_table());
    for key in [
        format!("{}-{}", spec.gas, spec.liquid),
        format!("{}-{}", spec.liquid, spec.gas),
    ] {
        let Some(v) = st.and_then(|s| s.get(&key)) else {
            continue;
        };
        let sigma = v.as_float().or(v.as_integer().map(|i| i as f64));
        if !sigma.is_some_and(|s| s.is_normal() && s > 0.0) {
            return Err(format!(
                "key `surface_tension.{key}`: a droplet case needs a positive tension between its liquid and its gas (We = ρg u0² d0 / σ; got {})",
                sigma.map_or(v.to_string(), |s| format!("{s:e}"))
            ));
        }
    }
    let rho = |n: &str| fluids.iter().find(|f| f.0 == n).map_or(1.0, |f| f.1);
    let tstar = spec.d0 * (rho(&spec.liquid) / rho(&spec.gas)).sqrt() / spec.u0;
    let relax = spec.relax_time.unwrap_or(tstar);
    let d0 = spec.d0;
    let mirrored = spec.mirrored_axes(dim);
    let (h, l) = channel(&spec, &mirrored);
    let mut lo = vec![0.0; dim];
    let mut hi = vec![h; dim];
    hi[0] = l;
    for &a in &mirrored {
        lo[a] = 0.5 * h;
    }
    let mut centre = vec![0.5 * h; dim];
    centre[0] = spec.position() * d0;
    let vel_u0 = {
        let mut v = vec![0.0; dim];
        v[0] = spec.u0;
        v
    };
    let zero = vec![0.0; dim];
    if !t.contains_key("domain") {
        let mut pairs = vec![("lo", arr(&lo)), ("hi", arr(&hi))];
        if !mirrored.is_empty() {
            pairs.push((
                "symmetry",
                toml::Value::Array(
                    mirrored
                        .iter()
                        .map(|&a| toml::Value::String(format!("{}-", ["x", "y", "z"][a])))
                        .collect(),
                ),
            ));
        }
        t.insert("domain".into(), table(pairs));
    }
    if !t.contains_key("resolution") {
        t.insert(
            "resolution".into(),
            table(vec![("dx", toml::Value::Float(spec.dx()))]),
        );
    }
    if !t.contains_key("initial") {
        let mut init = vec![
            ("fluid", toml::Value::String(spec.gas.clone())),
            ("load_time", toml::Value::Float(relax)),
            ("load_velocity", arr(&vel_u0)),
        ];
        if let Some(k) = spec.relax_ke {
            // the simulated part's surface energy (halved per symmetry plane)
            let sigma = t
                .get("surface_tension")
                .and_then(|s| {
                    s.get(format!("{}-{}", spec.gas, spec.liquid))
                        .or_else(|| s.get(format!("{}-{}", spec.liquid, spec.gas)))
                })
                .and_then(|v| v.as_float())
                .unwrap_or(0.0);
            let area = if dim == 3 {
                std::f64::consts::PI * d0 * d0
            } else {
                std::f64::consts::PI * d0
            };
            let frac = 0.5f64.powi(mirrored.len() as i32);
            init.push(("load_below_ke", toml::Value::Float(k * sigma * area * frac)));
        }
        t.insert("initial".into(), table(init));
    }
    let moving = |name: &str, extra: Vec<(&str, toml::Value)>| {
        let mut p = vec![
            ("name", toml::Value::String(name.into())),
            ("velocity", arr(&zero)),
            ("change_time", toml::Value::Float(relax)),
            ("change_velocity", arr(&vel_u0)),
        ];
        p.extend(extra);
        table(p)
    };
    if !t.contains_key("wall") {
        let walls = channel_walls(dim, &mirrored)
            .into_iter()
            .map(|(a, up)| {
                let face = format!("{}{}", ["x", "y", "z"][a], if up { '+' } else { '-' });
                moving(
                    &format!("wall {face}"),
                    vec![("face", toml::Value::String(face.clone()))],
                )
            })
            .collect();
        t.insert("wall".into(), toml::Value::Array(walls));
    }
    if !t.contains_key("open") {
        let inlet = moving(
            "inlet",
            vec![
                ("face", toml::Value::String("x-".into())),
                ("kind", toml::Value::String("inlet".into())),
                ("fluid", toml::Value::String(spec.gas.clone())),
            ],
        );
        let outlet = table(vec![
            ("name", toml::Value::String("outlet".into())),
            ("face", toml::Value::String("x+".into())),
            ("kind", toml::Value::String("outlet".into())),
        ]);
        t.insert("open".into(), toml::Value::Array(vec![inlet, outlet]));
    }
    if !t.contains_key("region") {
        let mut regions = vec![table(vec![
            ("fluid", toml::Value::String(spec.liquid.clone())),
            ("shape", toml::Value::String("sphere".into())),
            ("center", arr(&centre)),
            ("radius", toml::Value::Float(0.5 * d0)),
            ("exact_volume", toml::Value::Boolean(true)),
        ])];
        if let (Some(inc), Some(di)) = (&spec.inclusion, spec.inclusion_diameter(dim)) {
            let off = spec.inclusion_offset(dim);
            let c: Vec<f64> = centre.iter().zip(&off).map(|(a, b)| a + b).collect();
            regions.push(table(vec![
                ("fluid", toml::Value::String(inc.fluid.clone())),
                ("shape", toml::Value::String("sphere".into())),
                ("center", arr(&c)),
                ("radius", toml::Value::Float(0.5 * di)),
                ("exact_volume", toml::Value::Boolean(true)),
            ]));
        }
        t.insert("region".into(), toml::Value::Array(regions));
    }
    if spec.levels() > 1 && !t.contains_key("refinement") {
        let hf = t
            .get("numerics")
            .and_then(|n| n.get("h_over_dx"))
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .unwrap_or(crate::kernel::KernelKind::Wendland.default_h_over_dx());
        let r = refinement_table(&spec, dim, &lo, &hi, &centre, hf)?;
        t.insert("refinement".into(), r);
    }
    if let Some(toml::Value::Table(case)) = t.get_mut("case")
        && !case.contains_key("end_time")
    {
        case.insert(
            "end_time".into(),
            toml::Value::Float(relax + spec.load_duration.unwrap_or(3.0) * tstar),
        );
    }
    Ok(())
}

/// The channel's height and length [m]. With levels, each extent of the
/// part simulated is rounded to the nearest multiple of the coarsest
/// spacing `dx·2^(levels−1)`, which the levels' lattices need (8.3 d0 at
/// 12 per d0 and two levels: 8.33 d0).
fn channel(spec: &DropletSpec, mirrored: &[usize]) -> (f64, f64) {
    let d0 = spec.d0;
    let (h, l) = (spec.height() * d0, spec.length() * d0);
    if spec.levels() == 1 {
        return (h, l);
    }
    let coarse = spec.dx() * (1u32 << (spec.levels() - 1)) as f64;
    // a mirrored axis simulates half the height
    let part = if mirrored.is_empty() { 1.0 } else { 0.5 };
    let round = |v: f64| (v / coarse).round().max(1.0) * coarse;
    (round(part * h) / part, round(l))
}

/// The channel's walls, (axis, upper face): both faces of every axis
/// across the stream but the lower face of a mirrored one (a symmetry
/// plane).
fn channel_walls(dim: usize, mirrored: &[usize]) -> Vec<(usize, bool)> {
    (1..dim)
        .flat_map(|k| [(k, false), (k, true)])
        .filter(|&(k, upper)| upper || !mirrored.contains(&k))
        .collect()
}

/// The `[refinement]` of `droplet.levels`: the box of level 0 holds the
/// liquid's region (`droplet.fine_region` from the drop's centre) by the
/// liquid's margin, `(f T + 4) h` ([`crate::refine::Refiner::fine_margin`];
/// T = `transition`, f = `ramp_inside`); the box of each coarser level l
/// holds the one before by the outer part of that one's ramp, `(1 − f) T h
/// 2^(l−1)`, and its own inner ramp and two of its supports, `(f T + 4) h
/// 2^l`; every face is rounded outwards to the coarsest lattice and kept
/// two coarsest supports from the inlet and the outlet. Faces beyond the channel's
/// walls or symmetry planes lie on them. With `follow`, the first box that
/// reaches a wall stays fixed ([`super::refinement::wall_gap`]) and is
/// lengthened downstream by `drift`, for the finer boxes to follow the drop
/// inside it.
fn refinement_table(
    spec: &DropletSpec,
    dim: usize,
    lo: &[f64],
    hi: &[f64],
    centre: &[f64],
    h_over_dx: f64,
) -> Result<toml::Value, String> {
    let levels = spec.levels();
    let dx = spec.dx();
    let h = h_over_dx * dx;
    let coarse = dx * (1u32 << (levels - 1)) as f64;
    let tr = spec.transition.unwrap_or(super::refinement::TRANSITION);
    let inside = spec.ramp_inside.unwrap_or(super::refinement::RAMP_INSIDE);
    let [up, down, across] = spec.fine_region().map(|v| v * spec.d0);
    let gap = super::refinement::open_gap(crate::kernel::KernelKind::Wendland, h_over_dx, coarse);
    // the boxes, finest first, each grown from the one before by its
    // nesting gap and snapped outwards; the box of level `drift_at` also
    // lengthened downstream by `drift`
    let lay = |drift_at: Option<usize>| -> Vec<super::refinement::LevelRegion> {
        let mut blo: Vec<f64> = (0..dim)
            .map(|k| centre[k] - if k == 0 { up } else { across })
            .collect();
        let mut bhi: Vec<f64> = (0..dim)
            .map(|k| centre[k] + if k == 0 { down } else { across })
            .collect();
        let mut out = Vec::new();
        for level in 0..levels - 1 {
            let grow = super::refinement::nest_gap(tr, inside, h, level);
            let extra = if drift_at == Some(level) {
                spec.drift.unwrap_or(DRIFT) * spec.d0
            } else {
                0.0
            };
            for k in 0..dim {
                let more = if k == 0 { extra } else { 0.0 };
                let snap_lo = ((blo[k] - grow - lo[k]) / coarse).floor() * coarse + lo[k];
                let snap_hi = ((bhi[k] + grow + more - lo[k]) / coarse).ceil() * coarse + lo[k];
                blo[k] = snap_lo.max(lo[k]);
                bhi[k] = snap_hi.min(hi[k]);
            }
            out.push(super::refinement::LevelRegion {
                level,
                lo: blo.clone(),
                hi: bhi.clone(),
            });
        }
        out
    };
    let mut boxes = lay(None);
    let mut drift_at = None;
    if spec.follow == Some(true) {
        // the finest box that stays fixed (it reaches a wall) holds the
        // drift of the finer ones, which follow the drop inside it
        let walls = channel_walls(dim, &spec.mirrored_axes(dim));
        let fixed = super::refinement::fixed_boxes(&boxes, &walls, lo, hi, levels, |l, wl| {
            super::refinement::wall_gap(crate::kernel::KernelKind::Wendland, h, tr, inside, l, wl)
        });
        if let Some(l) = (0..boxes.len()).find(|&i| fixed[i]) {
            drift_at = Some(boxes[l].level);
            boxes = lay(drift_at);
        }
    }
    let mut regions = Vec::new();
    for b in &boxes {
        let (x_lo, x_hi) = (lo[0] + gap, hi[0] - gap);
        if b.lo[0] < x_lo - 1e-9 * coarse || b.hi[0] > x_hi + 1e-9 * coarse {
            return Err(format!(
                "key `droplet.fine_region`: the box of level {} ({:.2} to {:.2} d0 along the channel) comes within two supports of the coarsest level ({:.2} d0) of the inlet or the outlet; lengthen the channel (`droplet.channel_length`), move the drop (`droplet.position`){} or narrow the region",
                b.level,
                b.lo[0] / spec.d0,
                b.hi[0] / spec.d0,
                gap / spec.d0,
                if drift_at.is_some_and(|l| b.level >= l) {
                    ", give the following boxes less room (`droplet.drift`)"
                } else {
                    ""
                }
            ));
        }
        regions.push(table(vec![
            ("level", toml::Value::Integer(b.level as i64)),
            ("lo", arr(&b.lo)),
            ("hi", arr(&b.hi)),
        ]));
    }
    let mut t = table(vec![
        ("levels", toml::Value::Integer(levels as i64)),
        ("transition", toml::Value::Float(tr)),
        ("ramp_inside", toml::Value::Float(inside)),
        ("region", toml::Value::Array(regions)),
    ]);
    if spec.follow == Some(true)
        && let toml::Value::Table(m) = &mut t
    {
        m.insert("follow".into(), toml::Value::String("x".into()));
    }
    Ok(t)
}
