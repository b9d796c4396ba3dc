//! The adaptive Verlet skin: how wide a margin the neighbour list keeps
//! beyond the kernel support, chosen from how fast the particles move.
//!
//! A wider skin lets the list live longer (it is valid while no particle
//! has moved more than half the skin) but makes the density pass, which
//! scans the whole list, longer: its entries grow as `(1 + x)^D` with the
//! skin `x` as a fraction of the support. With `r` the largest particle
//! displacement per step (as a fraction of the support), a list lives
//! `x / (2r)` steps, and the cost of a step, in units of a step at zero
//! skin, is modelled as
//!
//! ```text
//! f(x) = A ((1 + x)^D − 1) + 2 R r / x
//! ```
//!
//! with `A` the share of a step that scales with the list length and `R`
//! the cost of a rebuild, in steps. Measured on the 3D bench (216 000
//! particles, 2 threads): the density pass is 0.073 s of a 0.255 s step at
//! a skin of 0.02 and grows with the list entries (256 at 0.02, 304 at
//! 0.05, 436 at 0.15), so A ≈ 0.3; a rebuild costs 0.26–0.5 s, R ≈ 1.5.
//! `f` is convex, its minimum is where `f'(x) = 0`, found by bisection.
//!
//! The controller ([`SkinControl`]) is deterministic: it reads positions,
//! velocities, the step size and step counts only (never the clock), so a
//! run gives the same list sequence on any thread count, and a checkpoint
//! carries its state. Every step it measures the largest displacement since
//! the last rebuild and the largest |v| dt; the rate `r` is the larger of
//! that displacement over the list's age and |v| dt. The list is rebuilt
//!
//! * when it expires (a particle moved more than half the skin), with the
//!   skin that minimises `f` at the rate then;
//! * early, at ages 2, 4, 8, … steps, when the optimum is less than half
//!   the skin in use and the saving over the new list's life pays for the
//!   rebuild twice over (a slow flow: a relaxation, a drop at rest).
//!
//! The skin stays within `[min, max]`: `max` is the case's
//! `numerics.skin` (the open boundaries' slack is sized for it), `min` is
//! 0.02 of the support.

/// Share of a step's cost that scales with the list length (3D bench).
pub const LIST_SHARE: f64 = 0.3;
/// Cost of a rebuild in steps (3D bench).
pub const REBUILD_STEPS: f64 = 1.5;
/// Smallest skin, as a fraction of the support.
pub const MIN_FRACTION: f64 = 0.02;

/// The skin fraction `x` in `[lo, hi]` minimising
/// `f(x) = A((1+x)^D − 1) + 2 R r / x` for the displacement rate `rate`
/// (per step, as a fraction of the support), see the module doc.
pub fn optimal_fraction(rate: f64, dim: usize, lo: f64, hi: f64) -> f64 {
    let d = dim as i32;
    let df = |x: f64| {
        LIST_SHARE * dim as f64 * (1.0 + x).powi(d - 1) - 2.0 * REBUILD_STEPS * rate / (x * x)
    };
    if !(rate > 0.0) || df(lo) >= 0.0 {
        return lo;
    }
    if df(hi) <= 0.0 {
        return hi;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if df(m) < 0.0 { a = m } else { b = m }
    }
    0.5 * (a + b)
}

/// The modelled cost `f(x)` of a step (see the module doc).
pub fn step_cost(x: f64, rate: f64, dim: usize) -> f64 {
    LIST_SHARE * ((1.0 + x).powi(dim as i32) - 1.0) + 2.0 * REBUILD_STEPS * rate / x
}

/// What the adaptive skin decides after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// The list is still valid and worth keeping.
    Keep,
    /// Rebuild with this skin (absolute length): the list expired, or a
    /// much narrower one pays for the rebuild.
    Rebuild(f64),
}

/// State of the adaptive skin between rebuilds.
#[derive(Clone, Copy, Debug)]
pub struct SkinControl {
    /// Kernel support (the unit of the fractions).
    pub support: f64,
    /// Smallest and largest skin (absolute lengths).
    pub min: f64,
    pub max: f64,
    /// Steps since the last rebuild.
    pub age: u64,
}

impl SkinControl {
    pub fn new(support: f64, max: f64) -> Self {
        SkinControl {
            support,
            min: (MIN_FRACTION * support).min(max),
            max,
            age: 0,
        }
    }

    /// The best skin (absolute) at displacement rate `rate` (absolute, per
    /// step).
    pub fn best(&self, rate: f64, dim: usize) -> f64 {
        let s = self.support;
        s * optimal_fraction(rate / s, dim, self.min / s, self.max / s)
    }

    /// One step taken with the list built at skin `skin`: `max_disp` is the
    /// largest displacement since the rebuild, `v_dt` the largest |v| dt of
    /// the step (both over all ranks), `expired` whether the list no longer
    /// covers the support.
    pub fn after_step(
        &mut self,
        skin: f64,
        max_disp: f64,
        v_dt: f64,
        expired: bool,
        dim: usize,
    ) -> Decision {
        self.age += 1;
        let rate = (max_disp / self.age as f64).max(v_dt);
        let best = self.best(rate, dim);
        if expired {
            return Decision::Rebuild(best);
        }
        if self.age >= 2 && self.age.is_power_of_two() && best < 0.5 * skin {
            let s = self.support;
            let r = rate / s;
            let saving = step_cost(skin / s, r, dim) - step_cost(best / s, r, dim);
            let life = if rate > 0.0 {
                (0.5 * best / rate).min(1e6)
            } else {
                1e6
            };
            if saving * life > 2.0 * REBUILD_STEPS {
                return Decision::Rebuild(best);
            }
        }
        Decision::Keep
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optimum_is_where_the_cost_is_least() {
        // a grid search over the modelled cost agrees with the bisection
        for &rate in &[1e-5, 1e-4, 1e-3, 3e-3, 1e-2] {
            for dim in [2, 3] {
                let x = optimal_fraction(rate, dim, 0.02, 0.15);
                let grid = (0..=13000)
                    .map(|k| 0.02 + 1e-5 * k as f64)
                    .min_by(|a, b| step_cost(*a, rate, dim).total_cmp(&step_cost(*b, rate, dim)))
                    .unwrap();
                assert!(
                    (x - grid).abs() < 2e-5,
                    "rate {rate} dim {dim}: {x} vs {grid}"
                );
            }
        }
        // at rest the narrowest skin, in a fast flow the widest
        assert_eq!(optimal_fraction(0.0, 3, 0.02, 0.15), 0.02);
        assert_eq!(optimal_fraction(0.1, 3, 0.02, 0.15), 0.15);
    }

    #[test]
    fn a_slow_flow_narrows_the_skin_and_an_expired_list_widens_it() {
        let mut c = SkinControl::new(1.0, 0.15);
        // a displacement of 1e-4 support per step: the optimum is ~0.02
        let d1 = c.after_step(0.15, 1e-4, 1e-4, false, 3);
        assert_eq!(d1, Decision::Keep, "age 1: no early rebuild");
        match c.after_step(0.15, 2e-4, 1e-4, false, 3) {
            Decision::Rebuild(s) => assert!(s < 0.05, "narrower skin {s}"),
            Decision::Keep => panic!("a slow flow keeps the wide skin"),
        }
        // after a sudden load the list expires in one step: the skin
        // follows the new rate (0.01 of the support per step)
        let mut c = SkinControl::new(1.0, 0.15);
        match c.after_step(0.02, 0.011, 0.01, true, 3) {
            Decision::Rebuild(s) => assert!(s > 0.1, "wider skin {s}"),
            Decision::Keep => panic!("an expired list is kept"),
        }
    }
}
