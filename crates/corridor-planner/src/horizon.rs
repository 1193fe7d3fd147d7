//! The planner's horizon in time: how many stages, and how long each is
//! ([`Horizon`]; the time grid of the MPC problem, [`corridor_mpc::TimeGrid`]).

use crate::settings_error::{AllowedRange, SettingsError};
use corridor_mpc::{TimeGrid, PAPER_DT, PAPER_HORIZON};

/// The largest number of horizon stages a planner accepts.
const MAX_STEPS: usize = 10_000;

/// The planner's horizon: its stages and their intervals. The first interval is the control
/// period (the time between two planner steps, [`Horizon::control_period`]).
///
/// ```
/// use corridor_planner::{GradedHorizon, Horizon};
/// let paper = Horizon::Uniform { steps: 30, dt_s: 0.075 };
/// assert!((paper.lookahead_s() - 2.25).abs() < 1e-12);
/// let graded = Horizon::Graded(GradedHorizon::FIVE_SECONDS);
/// assert_eq!(graded.steps(), 30);
/// assert_eq!(graded.control_period(), 0.075);
/// assert!((graded.lookahead_s() - 5.0).abs() < 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Horizon {
    /// `steps` stages of `dt_s` seconds each (the paper: 30 of 0.075 s, a 2.25 s lookahead).
    Uniform {
        /// Number of stages `N` (1..=10000).
        steps: usize,
        /// Every stage's interval, and the control period, s (finite, positive).
        dt_s: f64,
    },
    /// Fine steps first, coarser later ([`GradedHorizon`]).
    Graded(GradedHorizon),
}

/// A non-uniform horizon of `steps` stages spanning `lookahead_s`: `fine_steps` stages of
/// `fine_dt_s` (the control period) first, then intervals growing geometrically,
/// `fine_dt_s r, fine_dt_s r², …`, with the ratio `r >= 1` that makes them add up to the
/// lookahead. Why geometric: neighbouring stages differ by the same small factor, so the
/// cost's time weights and the warm start's interpolation see no jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradedHorizon {
    /// The time the horizon spans, s: at least `steps * fine_dt_s`.
    pub lookahead_s: f64,
    /// The interval of the fine stages, and the control period, s (finite, positive).
    pub fine_dt_s: f64,
    /// Number of fine stages at the start (1..steps).
    pub fine_steps: usize,
    /// Number of stages `N` (2..=10000).
    pub steps: usize,
}

impl GradedHorizon {
    /// 5 s in 30 stages: 10 of 0.075 s (the paper's control period, 0.75 s), then 20 growing
    /// to 0.43 s — about what the paper's 30 uniform stages cost per step, over more
    /// than twice their lookahead.
    pub const FIVE_SECONDS: GradedHorizon = GradedHorizon {
        lookahead_s: 5.0,
        fine_dt_s: PAPER_DT,
        fine_steps: 10,
        steps: PAPER_HORIZON,
    };

    /// The growth ratio `r` of the coarse intervals (bisection to 1e-15 relative; 1 when the
    /// lookahead is exactly `steps * fine_dt_s`).
    pub fn ratio(&self) -> f64 {
        let m = self.steps.saturating_sub(self.fine_steps);
        let rest = self.lookahead_s - self.fine_steps as f64 * self.fine_dt_s;
        let span = |r: f64| {
            (1..=m)
                .map(|j| self.fine_dt_s * r.powi(j as i32))
                .sum::<f64>()
        };
        if m == 0 || span(1.0) >= rest {
            return 1.0;
        }
        let (mut lo, mut hi) = (1.0, 2.0);
        while span(hi) < rest && hi < 1e6 {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if span(mid) < rest {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-15 * hi {
                break;
            }
        }
        0.5 * (lo + hi)
    }

    /// The intervals `dt_0..dt_{N-1}`, s.
    pub fn intervals(&self) -> Vec<f64> {
        let r = self.ratio();
        let coarse = self.steps.saturating_sub(self.fine_steps);
        let mut v = vec![self.fine_dt_s; self.fine_steps.min(self.steps)];
        v.extend((1..=coarse).map(|j| self.fine_dt_s * r.powi(j as i32)));
        v
    }

    fn validate(&self) -> Result<(), SettingsError> {
        AllowedRange::Count {
            min: 2,
            max: MAX_STEPS,
        }
        .check("horizon.steps", self.steps as f64)?;
        AllowedRange::Positive.check("horizon.fine_dt_s", self.fine_dt_s)?;
        AllowedRange::Count {
            min: 1,
            max: self.steps - 1,
        }
        .check("horizon.fine_steps", self.fine_steps as f64)?;
        AllowedRange::AtLeast(self.steps as f64 * self.fine_dt_s)
            .check("horizon.lookahead_s", self.lookahead_s)
    }
}

impl Default for Horizon {
    /// The paper's: 30 uniform stages of 0.075 s.
    fn default() -> Self {
        Horizon::Uniform {
            steps: PAPER_HORIZON,
            dt_s: PAPER_DT,
        }
    }
}

impl Horizon {
    /// Number of stages `N`.
    pub fn steps(&self) -> usize {
        match self {
            Horizon::Uniform { steps, .. } => *steps,
            Horizon::Graded(g) => g.steps,
        }
    }

    /// The control period `dt_0`, s: the first interval, the time between planner steps.
    pub fn control_period(&self) -> f64 {
        match self {
            Horizon::Uniform { dt_s, .. } => *dt_s,
            Horizon::Graded(g) => g.fine_dt_s,
        }
    }

    /// The time the horizon spans, `t_N`, s.
    pub fn lookahead_s(&self) -> f64 {
        match self {
            Horizon::Uniform { steps, dt_s } => *steps as f64 * dt_s,
            Horizon::Graded(g) => g.intervals().iter().sum(),
        }
    }

    /// The horizon that looks `lookahead_s` seconds ahead in the paper's 30 stages from its
    /// 0.075 s control period: the paper's uniform one for 2.25 s, a graded one (10 fine
    /// stages, then growing, as [`GradedHorizon::FIVE_SECONDS`]) for longer. Why this
    /// shape: the per-step cost stays that of N = 30 (`docs/measurements/horizon-grid.md`).
    ///
    /// ```
    /// use corridor_planner::{GradedHorizon, Horizon};
    /// assert_eq!(Horizon::for_lookahead(2.25).unwrap(), Horizon::default());
    /// assert_eq!(
    ///     Horizon::for_lookahead(5.0).unwrap(),
    ///     Horizon::Graded(GradedHorizon::FIVE_SECONDS)
    /// );
    /// assert_eq!(Horizon::for_lookahead(1.0).unwrap_err().field, "horizon.lookahead_s");
    /// ```
    ///
    /// # Errors
    /// [`SettingsError`] naming `horizon.lookahead_s` when it is not finite or shorter than
    /// 2.25 s.
    pub fn for_lookahead(lookahead_s: f64) -> Result<Horizon, SettingsError> {
        let paper = PAPER_HORIZON as f64 * PAPER_DT;
        AllowedRange::AtLeast(paper - 1e-9).check("horizon.lookahead_s", lookahead_s)?;
        if lookahead_s <= paper + 1e-9 {
            return Ok(Horizon::default());
        }
        Ok(Horizon::Graded(GradedHorizon {
            lookahead_s,
            ..GradedHorizon::FIVE_SECONDS
        }))
    }

    /// The MPC problem's time grid: [`TimeGrid::Uniform`] for a uniform horizon (the numbers
    /// of `dt`, exactly), explicit intervals for a graded one.
    pub fn grid(&self) -> TimeGrid {
        match self {
            Horizon::Uniform { dt_s, .. } => TimeGrid::Uniform { dt: *dt_s },
            Horizon::Graded(g) => TimeGrid::Intervals(g.intervals()),
        }
    }

    /// Checks the horizon.
    ///
    /// # Errors
    /// [`SettingsError`] naming the bad field: `horizon` and `dt` for a uniform horizon,
    /// `horizon.steps`, `horizon.fine_dt_s`, `horizon.fine_steps`, `horizon.lookahead_s` for
    /// a graded one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        match self {
            Horizon::Uniform { steps, dt_s } => {
                AllowedRange::Count {
                    min: 1,
                    max: MAX_STEPS,
                }
                .check("horizon", *steps as f64)?;
                AllowedRange::Positive.check("dt", *dt_s)
            }
            Horizon::Graded(g) => g.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_graded_grid_spans_its_lookahead_from_the_control_period() {
        let g = GradedHorizon::FIVE_SECONDS;
        let v = g.intervals();
        assert_eq!(v.len(), 30);
        assert!(v[..10].iter().all(|&d| d == 0.075));
        assert!(v.windows(2).all(|w| w[1] >= w[0]));
        assert!((v.iter().sum::<f64>() - 5.0).abs() < 1e-9);
        assert!(v[29] > 0.4 && v[29] < 0.45, "{}", v[29]);
    }

    #[test]
    fn bad_graded_fields_are_named() {
        let g = GradedHorizon::FIVE_SECONDS;
        let field = |h: GradedHorizon| Horizon::Graded(h).validate().unwrap_err().field;
        let short = GradedHorizon {
            lookahead_s: 1.0,
            ..g
        };
        assert_eq!(field(short), "horizon.lookahead_s");
        let fine = GradedHorizon {
            fine_steps: 30,
            ..g
        };
        assert_eq!(field(fine), "horizon.fine_steps");
        let dt = GradedHorizon {
            fine_dt_s: f64::NAN,
            ..g
        };
        assert_eq!(field(dt), "horizon.fine_dt_s");
        let steps = GradedHorizon { steps: 1, ..g };
        assert_eq!(field(steps), "horizon.steps");
        assert!(Horizon::Graded(g).validate().is_ok());
    }
}
