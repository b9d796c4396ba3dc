//! The `[refinement]` table: resolution levels in fixed boxes (see
//! [`crate::physics::levels`] and [`crate::refine`]; issue 20).
//!
//! ```toml
//! [refinement]
//! levels = 2                 # level l has the spacing dx·2^l
//! [[refinement.region]]      # boxes of the finer levels
//! level = 0
//! lo = [0.0, 0.0]
//! hi = [0.1, 0.5]
//! ```
//!
//! A point takes the finest level whose box holds it (boxes are closed and
//! extend through the walls behind the domain's faces), the coarsest,
//! `levels − 1`, outside every box. Box faces lie on the coarsest lattice
//! so that the levels' lattices tile the domain without gaps.
//! Particles change level where they cross a region's edge
//! ([`crate::refine`]; `adapt = false` keeps them at their first level).
//! Every fluid but `initial.fluid` (the gas) must lie inside a box of
//! level 0, by the h ramp and two supports ([`crate::refine::Refiner::fine_margin`]),
//! at the start and throughout the run (checked at every rebuild): the
//! surface-tension passes then see the finest level only. One MPI rank
//! only, yet (`droplet.levels` writes this table for the droplet
//! experiment). An obstacle should
//! lie inside one level's box (its wall particles take the lattice of the
//! level where they are); an inlet or outlet face lies in the coarsest
//! level, two of its kernel supports from every finer box. `follow = "x"`
//! moves every box with the centroid of the fluids other than the gas along
//! x ([`crate::refine`], "Following"; validated by `validate_follow`).

use super::Case;
use crate::physics::levels::MAX_LEVELS;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// Number of levels, 2 to 4.
    pub levels: usize,
    /// The boxes of the finer levels.
    #[serde(default)]
    pub region: Vec<LevelRegion>,
    /// Width of the band inside a region's edge over which h doubles to
    /// the next level's, in smoothing lengths of the region's level
    /// (default [`TRANSITION`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition: Option<f64>,
    /// The part of that band inside the finer region, 0 to 1 (default 1:
    /// all of it; 0 puts the ramp on the coarse side, where its particles
    /// have fewer neighbours, see [`crate::refine`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_inside: Option<f64>,
    /// Whether particles change level where they cross a region's edge
    /// (split and merged, see [`crate::refine`]; default true); false
    /// keeps every particle's level from the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adapt: Option<bool>,
    /// The axes along which the boxes follow the centroid of the fluids
    /// other than `initial.fluid`, e.g. "x" (default: none, fixed boxes;
    /// see [`crate::refine`], "Following").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follow: Option<String>,
}

/// Default width of the transition band, in smoothing lengths of the finer
/// level: 2 left clumps where the levels meet, 4 and more do not;
/// 6 halves the pressure disturbance of a flow through a level edge
/// against 4 (docs/multi-resolution.md).
pub const TRANSITION: f64 = 6.0;

/// Default part of the transition band inside the finer region (all of
/// it).
pub const RAMP_INSIDE: f64 = 1.0;

/// How far a box of a finer level keeps from an open face: two kernel
/// supports of the coarsest level (spacing `coarse`), whose lattice the
/// face's particles take (its markers average the fluid within one).
pub fn open_gap(kernel: crate::kernel::KernelKind, h_over_dx: f64, coarse: f64) -> f64 {
    2.0 * kernel.support_factor() * h_over_dx * coarse
}

/// A box of one finer level.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LevelRegion {
    /// The level inside (below `levels − 1`).
    pub level: usize,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Refinement {
    /// The regions of a resolved case of dimension D, for the build and
    /// the run (see [`crate::refine`]).
    pub fn refiner<const D: usize>(&self, c: &Case) -> crate::refine::Refiner<D> {
        let h = c.h_over_dx() * c.dx();
        crate::refine::Refiner {
            levels: self.levels,
            boxes: self
                .region
                .iter()
                .map(|r| crate::refine::LevelBox {
                    level: r.level,
                    lo: std::array::from_fn(|k| r.lo[k]),
                    hi: std::array::from_fn(|k| r.hi[k]),
                })
                .collect(),
            dx: c.dx(),
            h,
            transition: self.transition.unwrap_or(TRANSITION),
            ramp_inside: self.ramp_inside.unwrap_or(RAMP_INSIDE),
            dom_lo: std::array::from_fn(|k| c.domain.lo[k]),
            dom_hi: std::array::from_fn(|k| c.domain.hi[k]),
            adapt: self.adapt.unwrap_or(true),
            gas_phase: c.fluid_index(&c.initial.fluid).unwrap_or(0) as u8,
            follow: None,
        }
    }

    /// With `follow`: what `refiner`'s boxes need to follow the other
    /// fluids from their centroid `origin`, each box kept two coarsest
    /// supports from the domain's faces along a followed axis, as from an
    /// open face ([`open_gap`]).
    pub fn follower<const D: usize>(
        &self,
        c: &Case,
        refiner: &crate::refine::Refiner<D>,
        origin: [f64; D],
    ) -> Option<crate::refine::Follow<D>> {
        let axes = self.follow.as_deref()?;
        let gap = self.face_gap(c);
        Some(crate::refine::Follow {
            axes: std::array::from_fn(|k| axes.contains(["x", "y", "z"][k])),
            base: refiner.boxes.clone(),
            origin,
            lo_limit: std::array::from_fn(|k| c.domain.lo[k] + gap),
            hi_limit: std::array::from_fn(|k| c.domain.hi[k] - gap),
        })
    }

    /// How far a finer box keeps from an open face, and a following one
    /// from the domain's faces along a followed axis: [`open_gap`].
    fn face_gap(&self, c: &Case) -> f64 {
        let coarse = c.dx() * (1u32 << (self.levels - 1)) as f64;
        open_gap(c.kernel(), c.h_over_dx(), coarse)
    }

    /// `follow`: known axes once each, not periodic or mirrored, the gas
    /// by the continuity density (its particles' edge normals are laid at
    /// the build, which only the summation density reads), no obstacle,
    /// every box two coarsest supports from the domain's faces along a
    /// followed axis and its outer ramp and one coarsest support from
    /// every face wall across them.
    fn validate_follow(&self, c: &Case) -> Result<(), String> {
        let Some(f) = self.follow.as_deref() else {
            return Ok(());
        };
        let d = c.case.dim;
        let names = &["x", "y", "z"][..d];
        let bad = f.is_empty()
            || f.chars()
                .any(|ch| !names.contains(&ch.to_string().as_str()))
            || (0..d).any(|k| f.matches(names[k]).count() > 1);
        if bad {
            return Err(format!(
                "key `refinement.follow`: the axes to follow, each once, from {} (got \"{f}\")",
                names.join(", ")
            ));
        }
        let axes: Vec<usize> = (0..d).filter(|&k| f.contains(names[k])).collect();
        let periodic = c.periodic();
        let sym = c.symmetry_faces();
        for &k in &axes {
            if periodic[k] || sym.iter().any(|&(a, _)| a == k) {
                return Err(format!(
                    "key `refinement.follow`: axis {} is periodic or has a symmetry plane; the boxes can follow only along a bounded axis",
                    names[k]
                ));
            }
        }
        // continuity and continuity-gas both continue the gas
        if !c.continuity_density() {
            return Err(
                "key `refinement.follow`: following boxes need the continuity density in the gas (`numerics.density` = \"continuity\" or \"continuity-gas\", the defaults with levels)"
                    .into(),
            );
        }
        if c.wall.iter().any(|w| w.face.is_none()) {
            return Err(
                "key `refinement.follow`: not with an obstacle (`[[wall]]` without `face`): its wall particles keep the level they were laid at"
                    .into(),
            );
        }
        let gap_along = self.face_gap(c);
        // across the followed axes a box keeps its outer ramp and one
        // coarsest support from a wall, so that only coarsest particles
        // meet it, as its wall particles are
        let h = c.h_over_dx() * c.dx();
        let support = c.kernel().support_factor() * h * (1u32 << (self.levels - 1)) as f64;
        let outer = (1.0 - self.ramp_inside.unwrap_or(RAMP_INSIDE))
            * self.transition.unwrap_or(TRANSITION)
            * h;
        for (i, r) in self.region.iter().enumerate() {
            let wall_gap = outer * (1u32 << r.level) as f64 + support;
            for k in 0..d {
                for (upper, dist) in [
                    (false, r.lo[k] - c.domain.lo[k]),
                    (true, c.domain.hi[k] - r.hi[k]),
                ] {
                    let wall = c.wall.iter().any(|w| w.face() == Some((k, upper)));
                    let gap = if axes.contains(&k) {
                        gap_along
                    } else {
                        wall_gap
                    };
                    if (axes.contains(&k) || wall) && dist < gap * (1.0 - 1e-9) {
                        return Err(format!(
                            "key `refinement.follow`: the box `refinement.region[{i}]` (level {}) lies {dist:.3e} m from the face {}{}, closer than {gap:.3e} m{}; narrow the region (`droplet.fine_region`), widen or lengthen the domain, or use fewer levels",
                            r.level,
                            names[k],
                            if upper { "+" } else { "-" },
                            if axes.contains(&k) {
                                " (two coarsest supports)"
                            } else {
                                " (its outer ramp and a coarsest support): a box cannot slide along a wall, whose particles keep the level they were laid at"
                            }
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    pub(super) fn validate(&self, c: &Case) -> Result<(), String> {
        let d = c.case.dim;
        if !(2..=MAX_LEVELS).contains(&self.levels) {
            return Err(format!(
                "key `refinement.levels`: must be 2 to {MAX_LEVELS} (got {})",
                self.levels
            ));
        }
        if c.kernel() != crate::kernel::KernelKind::Wendland {
            return Err(
                "table `refinement`: resolution levels need `numerics.kernel = \"wendland\"`"
                    .into(),
            );
        }
        let coarse = c.dx() * (1u32 << (self.levels - 1)) as f64;
        let on_lattice = |v: f64| ((v / coarse) - (v / coarse).round()).abs() < 1e-6;
        for k in 0..d.min(c.domain.lo.len()).min(c.domain.hi.len()) {
            if !on_lattice(c.domain.hi[k] - c.domain.lo[k]) {
                return Err(format!(
                    "table `refinement`: the domain's extent along axis {k} ({:e}) must be a multiple of the coarsest spacing dx·2^{} = {coarse:e}",
                    c.domain.hi[k] - c.domain.lo[k],
                    self.levels - 1
                ));
            }
        }
        if let Some(t) = self.transition
            && !(t >= 0.0 && t.is_finite())
        {
            return Err(format!(
                "key `refinement.transition`: must be ≥ 0, in smoothing lengths (got {t})"
            ));
        }
        if let Some(f) = self.ramp_inside
            && !(0.0..=1.0).contains(&f)
        {
            return Err(format!(
                "key `refinement.ramp_inside`: the part of the h ramp inside the finer region, 0 to 1 (got {f})"
            ));
        }
        for (i, r) in self.region.iter().enumerate() {
            let key = |k: &str| format!("refinement.region[{i}].{k}");
            if r.level + 1 >= self.levels {
                return Err(format!(
                    "key `{}`: must be below the coarsest level {} (got {})",
                    key("level"),
                    self.levels - 1,
                    r.level
                ));
            }
            for (name, v) in [("lo", &r.lo), ("hi", &r.hi)] {
                if v.len() != d || v.iter().any(|x| !x.is_finite()) {
                    return Err(format!("key `{}`: needs {d} finite components", key(name)));
                }
                for k in 0..d {
                    if !on_lattice(v[k] - c.domain.lo[k]) {
                        return Err(format!(
                            "key `{}`: component {k} ({:e}) must lie on the coarsest lattice, `domain.lo` + a multiple of dx·2^{} = {coarse:e}",
                            key(name),
                            v[k],
                            self.levels - 1
                        ));
                    }
                }
            }
            if (0..d).any(|k| r.hi[k] <= r.lo[k]) {
                return Err(format!(
                    "key `{}`: must exceed `{}` in every component",
                    key("hi"),
                    key("lo")
                ));
            }
            // an open face lies in the coarsest level, two of its kernel
            // supports from any finer box (its markers average the fluid
            // within one support)
            let gap = self.face_gap(c);
            for o in &c.open {
                let Some((axis, upper)) = super::parse_face(&o.face) else {
                    continue;
                };
                let dist = if upper {
                    c.domain.hi[axis] - r.hi[axis]
                } else {
                    r.lo[axis] - c.domain.lo[axis]
                };
                if dist < gap * (1.0 - 1e-9) {
                    return Err(format!(
                        "key `{}`: the box comes within {dist:e} m of the open face `{}`; keep it two kernel supports of the coarsest level ({gap:e} m) away (the face's particles are of the coarsest level)",
                        key(if upper { "hi" } else { "lo" }),
                        o.face
                    ));
                }
            }
        }
        self.validate_follow(c)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::Case;

    pub(crate) const CHANNEL: &str = r#"
[case]
name = "c"
dim = 2
end_time = 1.0
[domain]
lo = [0.0, 0.0]
hi = [1.2, 1.0]
[resolution]
dx = 0.05
[[fluid]]
name = "water"
density = 1.0
viscosity = 0.1
[initial]
fluid = "water"
[[wall]]
face = "y-"
[[wall]]
face = "y+"
[refinement]
levels = 2
[[refinement.region]]
level = 0
lo = [0.0, 0.0]
hi = [1.2, 0.5]
"#;

    fn err(text: &str) -> String {
        match Case::parse(text, "c.toml", &[]) {
            Ok(_) => String::new(),
            Err(e) => e.to_string(),
        }
    }

    /// Bad values are refused with the key that holds them.
    #[test]
    fn refused_with_their_key() {
        assert_eq!(err(CHANNEL), "");
        let e = err(&CHANNEL.replace("levels = 2", "levels = 5"));
        assert!(e.contains("refinement.levels"), "{e}");
        let e = err(&CHANNEL.replace("level = 0", "level = 1"));
        assert!(e.contains("refinement.region[0].level"), "{e}");
        let e = err(&CHANNEL.replace("hi = [1.2, 0.5]", "hi = [1.2, 0.55]"));
        assert!(
            e.contains("refinement.region[0].hi") && e.contains("coarsest lattice"),
            "{e}"
        );
        let e = err(&CHANNEL.replace("hi = [1.2, 1.0]", "hi = [1.25, 1.0]"));
        assert!(e.contains("axis 0") && e.contains("multiple"), "{e}");
        let e = err(&CHANNEL.replace("levels = 2", "levels = 2\ntransition = -1.0"));
        assert!(e.contains("refinement.transition"), "{e}");
        let e = err(&CHANNEL.replace("levels = 2", "levels = 2\nfoo = 1"));
        assert!(e.contains("foo"), "{e}");
        let two = CHANNEL.replace(
            "[initial]",
            "[[fluid]]\nname = \"oil\"\ndensity = 1.0\nviscosity = 0.1\n[initial]",
        );
        // two fluids: valid (where the second lies is checked by the build)
        assert_eq!(err(&two), "");
        // the density's form and its diffusion coefficient
        let numerics = |keys: &str| {
            CHANNEL.replace(
                "[[wall]]\nface = \"y-\"",
                &format!("[numerics]\n{keys}\n[[wall]]\nface = \"y-\""),
            )
        };
        assert_eq!(err(&numerics("density = \"summation\"")), "");
        let e = err(&numerics("density_diffusion = 2.0"));
        assert!(e.contains("numerics.density_diffusion"), "{e}");
        let e = err(&numerics("density = \"mass\""));
        assert!(e.contains("density"), "{e}");
        let uniform = |keys: &str| {
            let t = numerics(keys);
            t[..t.find("[refinement]").unwrap()].to_string()
        };
        // the continuity density on one level (the control of a run with levels)
        assert_eq!(err(&uniform("density = \"continuity\"")), "");
        assert_eq!(
            err(&uniform(
                "density = \"continuity-gas\"\ndensity_diffusion = 0.05"
            )),
            ""
        );
        let e = err(&uniform("density_diffusion = 0.1"));
        assert!(e.contains("numerics.density_diffusion"), "{e}");
        // the gas's whole shift at an interface needs its continuity density
        assert_eq!(
            err(&uniform(
                "density = \"continuity\"\ninterface_shifting = \"gas-full\""
            )),
            ""
        );
        let e = err(&uniform("interface_shifting = \"gas-full\""));
        assert!(e.contains("numerics.interface_shifting"), "{e}");
        let e = err(&uniform("interface_shifting = \"normal\""));
        assert!(e.contains("interface_shifting"), "{e}");
        // the corrected diffusion at an interface: a continuity density only
        assert_eq!(
            err(&uniform(
                "density = \"continuity\"\ninterface_diffusion = true"
            )),
            ""
        );
        let e = err(&uniform("interface_diffusion = true"));
        assert!(e.contains("numerics.interface_diffusion"), "{e}");
        // the relaxation to the number density at an interface: a
        // continuity density, a time from 0 (off), not with the corrected
        // term unless off
        for good in [
            "density = \"continuity\"\ninterface_relaxation = 1.0",
            "density = \"continuity\"\ninterface_relaxation = 0.0",
            "density = \"continuity\"\ninterface_relaxation = 0.0\ninterface_diffusion = true",
        ] {
            assert_eq!(err(&uniform(good)), "", "{good}");
        }
        for bad in [
            "interface_relaxation = 1.0",
            "density = \"continuity\"\ninterface_relaxation = -2.0",
            "density = \"continuity\"\ninterface_relaxation = 2e4",
            "density = \"continuity\"\ninterface_relaxation = 1.0\ninterface_diffusion = true",
        ] {
            let e = err(&uniform(bad));
            assert!(e.contains("numerics.interface_relaxation"), "{bad}: {e}");
        }
        // an open face two coarse supports from every finer box
        let open = |lo: &str, hi: &str| {
            CHANNEL
                .replace("lo = [0.0, 0.0]\nhi = [1.2, 0.5]", &format!("lo = {lo}\nhi = {hi}"))
                .replace("[refinement]", "[[open]]\nface = \"x-\"\nkind = \"inlet\"\nvelocity = [1.0, 0.0]\n[[open]]\nface = \"x+\"\nkind = \"outlet\"\n[refinement]")
        };
        let e = err(&open("[0.0, 0.0]", "[1.2, 0.5]"));
        assert!(
            e.contains("refinement.region[0].lo") && e.contains("`x-`"),
            "{e}"
        );
        let e = err(&open("[0.8, 0.0]", "[1.1, 0.5]"));
        assert!(
            e.contains("refinement.region[0].hi") && e.contains("`x+`"),
            "{e}"
        );
    }

    /// With levels the continuity density is the default, with its δ.
    #[test]
    fn levels_default_to_the_continuity_density() {
        let n = Case::parse(CHANNEL, "c.toml", &[])
            .unwrap()
            .resolve()
            .numerics;
        assert_eq!(n.density, crate::physics::DensityForm::Continuity);
        assert_eq!(
            n.density_diffusion,
            crate::case::defaults::DENSITY_DIFFUSION
        );
    }

    /// `continuity-gas`: the gas (`initial.fluid`) by continuity, every
    /// other fluid by (4); `continuity`: every fluid by continuity.
    #[test]
    fn continuity_gas_sums_every_fluid_but_the_gas() {
        let two = CHANNEL.replace(
            "[initial]",
            "[[fluid]]\nname = \"oil\"\ndensity = 1.0\nviscosity = 0.1\n[initial]",
        );
        let model = |form: &str| {
            let text = two.replace(
                "[[wall]]\nface = \"y-\"",
                &format!("[numerics]\ndensity = \"{form}\"\n[[wall]]\nface = \"y-\""),
            );
            crate::case::build::model(&Case::parse(&text, "c.toml", &[]).unwrap().resolve())
        };
        let m = model("continuity-gas");
        assert!(m.continued(0) && !m.continued(1));
        let m = model("continuity");
        assert!(m.continued(0) && m.continued(1));
        let m = model("summation");
        assert!(!m.continued(0) && !m.continued(1) && m.continuity.is_none());
    }
}
