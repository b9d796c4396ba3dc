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
//! moves the boxes with the centroid of the fluids other than the gas
//! along x; a box that reaches a wall across stays fixed and the finer
//! ones follow inside it ([`crate::refine`], "Following"; planned and
//! validated by `follow_plan`).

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

/// How far the box of level `level` reaches beyond what it holds: its
/// inner ramp and two of its supports, `(f T + 4) h 2^l`, and, from level 1
/// on, the outer part of the finer level's ramp, `(1 − f) T h 2^(l−1)`
/// (T = `transition`, f = `ramp_inside`, h level 0's). Level 0's is the
/// liquid's margin ([`crate::refine::Refiner::fine_margin`]); the droplet
/// nests its boxes by it, and a box that follows keeps it inside a fixed
/// coarser one.
pub fn nest_gap(transition: f64, ramp_inside: f64, h: f64, level: usize) -> f64 {
    let mut g = crate::refine::reach(ramp_inside * transition, h) * (1u32 << level) as f64;
    if level >= 1 {
        g += (1.0 - ramp_inside) * transition * h * (1u32 << (level - 1)) as f64;
    }
    g
}

/// How far a box of `level` keeps from a face wall across the followed
/// axes if it is to follow: its outer ramp, `(1 − f) T h 2^l`, and one
/// kernel support at the level of the wall's particles there,
/// `wall_level`, so that only particles of that level meet the wall (its
/// particles keep the level they were laid at); a box closer stays fixed.
pub fn wall_gap(
    kernel: crate::kernel::KernelKind,
    h: f64,
    transition: f64,
    ramp_inside: f64,
    level: usize,
    wall_level: usize,
) -> f64 {
    let support = kernel.support_factor() * h * (1u32 << wall_level) as f64;
    (1.0 - ramp_inside) * transition * h * (1u32 << level) as f64 + support
}

/// Which boxes stay fixed when the others follow: from the coarsest level
/// to the finest, a box within `gap(level, wall_level)` ([`wall_gap`]) of
/// one of `walls` (axis, upper face), where `wall_level` is the finest
/// fixed coarser box overlapping it (the wall's particles under it are of
/// that level) or the coarsest level, `levels − 1`.
pub fn fixed_boxes(
    regions: &[LevelRegion],
    walls: &[(usize, bool)],
    dom_lo: &[f64],
    dom_hi: &[f64],
    levels: usize,
    gap: impl Fn(usize, usize) -> f64,
) -> Vec<bool> {
    let mut order: Vec<usize> = (0..regions.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(regions[i].level));
    let mut fixed = vec![false; regions.len()];
    for &i in &order {
        let r = &regions[i];
        let wall_level = (0..regions.len())
            .filter(|&j| fixed[j] && regions[j].level > r.level && overlap(r, &regions[j]))
            .map(|j| regions[j].level)
            .min()
            .unwrap_or(levels - 1);
        let g = gap(r.level, wall_level) * (1.0 - 1e-9);
        fixed[i] = walls.iter().any(|&(k, upper)| {
            if upper {
                dom_hi[k] - r.hi[k] < g
            } else {
                r.lo[k] - dom_lo[k] < g
            }
        });
    }
    fixed
}

/// Whether two boxes overlap (open intervals along every axis).
fn overlap(a: &LevelRegion, b: &LevelRegion) -> bool {
    (0..a.lo.len()).all(|k| a.lo[k] < b.hi[k] && b.lo[k] < a.hi[k])
}

/// Which boxes follow and how far ([`Refinement::follow_plan`]).
struct FollowPlan {
    axes: Vec<usize>,
    /// Per box: None where it stays fixed, else the interval its faces
    /// keep to along each axis.
    boxes: Vec<Option<Vec<(f64, f64)>>>,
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
    /// fluids from their centroid `origin` ([`Self::follow_plan`]).
    pub fn follower<const D: usize>(
        &self,
        c: &Case,
        refiner: &crate::refine::Refiner<D>,
        origin: [f64; D],
    ) -> Option<crate::refine::Follow<D>> {
        let plan = self.follow_plan(c).ok()??;
        let limit = |lims: &[(f64, f64)], upper: bool| -> [f64; D] {
            std::array::from_fn(|k| {
                let (lo, hi) = lims[k];
                if upper { hi } else { lo }
            })
        };
        Some(crate::refine::Follow {
            axes: std::array::from_fn(|k| plan.axes.contains(&k)),
            base: refiner.boxes.clone(),
            origin,
            moves: plan.boxes.iter().map(|b| b.is_some()).collect(),
            lo_limit: plan
                .boxes
                .iter()
                .map(|b| {
                    b.as_ref()
                        .map_or([f64::NEG_INFINITY; D], |l| limit(l, false))
                })
                .collect(),
            hi_limit: plan
                .boxes
                .iter()
                .map(|b| b.as_ref().map_or([f64::INFINITY; D], |l| limit(l, true)))
                .collect(),
        })
    }

    /// How far a finer box keeps from an open face, and a following one
    /// from the domain's faces along a followed axis: [`open_gap`].
    fn face_gap(&self, c: &Case) -> f64 {
        let coarse = c.dx() * (1u32 << (self.levels - 1)) as f64;
        open_gap(c.kernel(), c.h_over_dx(), coarse)
    }

    /// [`wall_gap`] of this table's box of `level` at a wall of
    /// `wall_level`.
    fn wall_gap(&self, c: &Case, level: usize, wall_level: usize) -> f64 {
        wall_gap(
            c.kernel(),
            c.h_over_dx() * c.dx(),
            self.transition.unwrap_or(TRANSITION),
            self.ramp_inside.unwrap_or(RAMP_INSIDE),
            level,
            wall_level,
        )
    }

    /// `follow`'s plan: the followed axes and, per box, None where it stays
    /// fixed ([`fixed_boxes`] with the face walls across the followed
    /// axes) or the interval along each axis its faces must keep
    /// to: [`Self::face_gap`] from the domain's faces and [`nest_gap`]
    /// inside every fixed box of a coarser level that overlaps it (which
    /// then bounds how far it may follow). Err names the key where the axes
    /// are malformed, a moving box holds a fixed one, no box can move, or a
    /// box lies past its limits at the start. Ok(None) without `follow`.
    fn follow_plan(&self, c: &Case) -> Result<Option<FollowPlan>, String> {
        let Some(f) = self.follow.as_deref() else {
            return Ok(None);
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
        let walls: Vec<(usize, bool)> = c
            .wall
            .iter()
            .filter_map(|w| w.face())
            .filter(|(k, _)| !axes.contains(k))
            .collect();
        let fixed = fixed_boxes(
            &self.region,
            &walls,
            &c.domain.lo,
            &c.domain.hi,
            self.levels,
            |l, wl| self.wall_gap(c, l, wl),
        );
        if fixed.iter().all(|&x| x) {
            return Err(format!(
                "key `refinement.follow`: every box of `refinement.region` lies within its outer ramp and one kernel support of a wall across the followed axes (at the level of the wall's particles there: {:.3e} m for level 0 at the coarsest), where it stays fixed (the wall's particles keep the level they were laid at), so none can follow; narrow the regions (`droplet.fine_region`) or widen the domain",
                self.wall_gap(c, 0, self.levels - 1)
            ));
        }
        let tr = self.transition.unwrap_or(TRANSITION);
        let inside = self.ramp_inside.unwrap_or(RAMP_INSIDE);
        let h = c.h_over_dx() * c.dx();
        let gap_along = self.face_gap(c);
        let mut boxes = Vec::new();
        for (i, r) in self.region.iter().enumerate() {
            if fixed[i] {
                boxes.push(None);
                continue;
            }
            let mut limits: Vec<(f64, f64)> = (0..d)
                .map(|k| (c.domain.lo[k] + gap_along, c.domain.hi[k] - gap_along))
                .collect();
            let mut by = vec![[None, None]; d];
            for (j, o) in self
                .region
                .iter()
                .enumerate()
                .filter(|&(j, o)| j != i && overlap(r, o))
            {
                if !fixed[j] {
                    continue;
                }
                if o.level <= r.level {
                    return Err(format!(
                        "key `refinement.follow`: the box `refinement.region[{i}]` (level {}) would follow, but it overlaps the box `refinement.region[{j}]` (level {}), which reaches a wall and stays fixed; a box that follows cannot hold a fixed finer one",
                        r.level, o.level
                    ));
                }
                let g = nest_gap(tr, inside, h, o.level);
                for &k in &axes {
                    if o.lo[k] + g > limits[k].0 {
                        limits[k].0 = o.lo[k] + g;
                        by[k][0] = Some(o.level);
                    }
                    if o.hi[k] - g < limits[k].1 {
                        limits[k].1 = o.hi[k] - g;
                        by[k][1] = Some(o.level);
                    }
                }
            }
            for &k in &axes {
                let tol = 1e-9 * gap_along;
                for (upper, past) in [
                    (false, r.lo[k] < limits[k].0 - tol),
                    (true, r.hi[k] > limits[k].1 + tol),
                ] {
                    if past {
                        let face = format!("{}{}", names[k], if upper { "+" } else { "-" });
                        return Err(match by[k][usize::from(upper)] {
                            None => format!(
                                "key `refinement.follow`: the box `refinement.region[{i}]` (level {}) lies closer to the face {face} than two coarsest supports ({gap_along:.3e} m); narrow the region (`droplet.fine_region`), widen or lengthen the domain, or use fewer levels",
                                r.level
                            ),
                            Some(l) => format!(
                                "key `refinement.follow`: the box `refinement.region[{i}]` (level {}) would follow inside the fixed box of level {l} (it reaches a wall), but its face {face} lies closer to that box's than its ramps and two supports ({:.3e} m); enlarge the fixed box (`droplet.drift`) or narrow the finer one",
                                r.level,
                                nest_gap(tr, inside, h, l)
                            ),
                        });
                    }
                }
            }
            boxes.push(Some(limits));
        }
        // a box at its limit waits while a finer one inside it may go on:
        // each following box's room is at most that of every following
        // coarser box that overlaps it (coarsest first, so it passes down)
        let mut order: Vec<usize> = (0..self.region.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(self.region[i].level));
        for &i in &order {
            for j in 0..self.region.len() {
                let (ri, rj) = (&self.region[i], &self.region[j]);
                if rj.level <= ri.level || !overlap(ri, rj) {
                    continue;
                }
                let (Some(li), Some(lj)) = (&boxes[i], &boxes[j]) else {
                    continue;
                };
                let mut li = li.clone();
                for &k in &axes {
                    li[k].0 = li[k].0.max(ri.lo[k] + (lj[k].0 - rj.lo[k]));
                    li[k].1 = li[k].1.min(ri.hi[k] + (lj[k].1 - rj.hi[k]));
                }
                boxes[i] = Some(li);
            }
        }
        Ok(Some(FollowPlan { axes, boxes }))
    }

    /// `follow`: known axes once each, not periodic or mirrored, the gas
    /// by the continuity density (its particles' edge normals are laid at
    /// the build, which only the summation density reads), no obstacle,
    /// and the boxes' plan ([`Self::follow_plan`]) consistent.
    fn validate_follow(&self, c: &Case) -> Result<(), String> {
        let Some(plan) = self.follow_plan(c)? else {
            return Ok(());
        };
        let names = ["x", "y", "z"];
        let periodic = c.periodic();
        let sym = c.symmetry_faces();
        for &k in &plan.axes {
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
