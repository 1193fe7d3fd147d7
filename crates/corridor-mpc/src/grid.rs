//! The time grid of a horizon: how long each stage's control is held, and what follows from
//! that (the times of the steps, the cost's time weights, and the warm start's resampling of a
//! previous solution onto the grid moved on by some time).

use crate::data::DataError;
use crate::layout::Layout;
use serde::{Deserialize, Serialize};

/// The intervals of a horizon's stages `k = 0..N-1`: stage `k`'s control `u_k` is held from
/// `t_k` to `t_{k+1} = t_k + dt_k`, and its RK4 step, steering-rate rows, lateral-acceleration
/// end rows and cost weights use `dt_k`. Step `k = 1..=N` is at `t_k = dt_0 + … + dt_{k-1}`
/// seconds from now.
///
/// In a problem's JSON a uniform grid is the field `"dt": 0.075` (as every stored problem
/// has it) and an explicit one `"intervals": [0.075, 0.075, 0.1, …]` (one per stage); exactly
/// one of the two must be given.
///
/// ```
/// use corridor_mpc::TimeGrid;
/// let g = TimeGrid::Intervals(vec![0.1, 0.1, 0.3]);
/// assert_eq!(g.time(3), 0.1 + 0.1 + 0.3);
/// assert_eq!(TimeGrid::Uniform { dt: 0.075 }.time(2), 2.0 * 0.075);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GridFields", into = "GridFields")]
pub enum TimeGrid {
    /// Every stage `dt` seconds long (the paper: 0.075 s); `t_k = k dt`.
    Uniform {
        /// Time step, s; finite and positive.
        dt: f64,
    },
    /// Stage `k`'s interval `dt_k`, s: one entry per stage (length `N`), each finite and
    /// positive.
    Intervals(Vec<f64>),
}

impl Default for TimeGrid {
    /// The paper's uniform 0.075 s.
    fn default() -> Self {
        TimeGrid::Uniform {
            dt: crate::PAPER_DT,
        }
    }
}

impl TimeGrid {
    /// Whether every stage has the same interval by construction ([`TimeGrid::Uniform`]).
    pub fn is_uniform(&self) -> bool {
        matches!(self, TimeGrid::Uniform { .. })
    }

    /// The interval of stage `k` (`dt_k`, s). On a validated grid `k < N`; beyond an explicit
    /// list the last interval, NaN for an empty one.
    pub fn interval(&self, k: usize) -> f64 {
        match self {
            TimeGrid::Uniform { dt } => *dt,
            TimeGrid::Intervals(v) => v.get(k).or(v.last()).copied().unwrap_or(f64::NAN),
        }
    }

    /// The control period: the first stage's interval `dt_0`, s.
    pub fn control_period(&self) -> f64 {
        self.interval(0)
    }

    /// `t_k`, s from now: `k dt` on a uniform grid (exactly that product, so a uniform grid
    /// gives the numbers it always gave), the sum of the first `k` intervals on an explicit one.
    pub fn time(&self, k: usize) -> f64 {
        match self {
            TimeGrid::Uniform { dt } => k as f64 * dt,
            TimeGrid::Intervals(v) => v.iter().take(k).sum(),
        }
    }

    /// Writes `dt_0..dt_{N-1}` into `out` (cleared first).
    pub fn fill_intervals(&self, horizon: usize, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..horizon).map(|k| self.interval(k)));
    }

    /// Writes `t_0 = 0, t_1, …, t_N` into `out` (cleared first), as [`TimeGrid::time`].
    pub fn fill_times(&self, horizon: usize, out: &mut Vec<f64>) {
        out.clear();
        match self {
            TimeGrid::Uniform { dt } => out.extend((0..=horizon).map(|k| k as f64 * dt)),
            TimeGrid::Intervals(v) => {
                let mut t = 0.0;
                out.push(t);
                for k in 0..horizon {
                    t += v.get(k).copied().unwrap_or(f64::NAN);
                    out.push(t);
                }
            }
        }
    }

    /// Checks the grid for a horizon of `horizon` stages.
    ///
    /// # Errors
    /// [`DataError::InvalidTimeStep`] for a bad uniform step, [`DataError::IntervalCount`] for
    /// a list of the wrong length, [`DataError::InvalidInterval`] naming the first interval
    /// that is not finite and positive (its stage `k` and value).
    pub fn validate(&self, horizon: usize) -> Result<(), DataError> {
        match self {
            TimeGrid::Uniform { dt } => {
                if !(dt.is_finite() && *dt > 0.0) {
                    return Err(DataError::InvalidTimeStep { dt: *dt });
                }
            }
            TimeGrid::Intervals(v) => {
                if v.len() != horizon {
                    return Err(DataError::IntervalCount {
                        expected: horizon,
                        found: v.len(),
                    });
                }
                if let Some((k, &value)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, d)| !(d.is_finite() && **d > 0.0))
                {
                    return Err(DataError::InvalidInterval { k, value });
                }
            }
        }
        Ok(())
    }
}

/// The JSON form of a [`TimeGrid`]: `dt` or `intervals`.
#[derive(Serialize, Deserialize)]
struct GridFields {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dt: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    intervals: Option<Vec<f64>>,
}

impl TryFrom<GridFields> for TimeGrid {
    type Error = &'static str;

    fn try_from(f: GridFields) -> Result<Self, Self::Error> {
        match (f.dt, f.intervals) {
            (Some(dt), None) => Ok(TimeGrid::Uniform { dt }),
            (None, Some(v)) => Ok(TimeGrid::Intervals(v)),
            (Some(_), Some(_)) => Err("give either `dt` or `intervals`, not both"),
            (None, None) => Err("missing the time grid: `dt` (s) or `intervals` (s per stage)"),
        }
    }
}

impl From<TimeGrid> for GridFields {
    fn from(g: TimeGrid) -> Self {
        match g {
            TimeGrid::Uniform { dt } => GridFields {
                dt: Some(dt),
                intervals: None,
            },
            TimeGrid::Intervals(v) => GridFields {
                dt: None,
                intervals: Some(v),
            },
        }
    }
}

/// The cost's time weights of stage `k` (see `docs/formulation.md`, "The time grid").
///
/// The paper's cost sums each term over the steps of a uniform grid; as a time integral
/// `∫ L dt ≈ dt Σ_k L_k`. On a non-uniform grid the same integral is `Σ_k dt_k L_k`, so,
/// relative to the first interval (which keeps the weights' meaning: per control period),
///
/// - a **running** term (accuracy and speed at step `k + 1`, which ends stage `k`; the
///   acceleration `a_k²` of the control held over stage `k`) is weighted by
///   `running = dt_k / dt_0`;
/// - a **change** term (jerk `(a_k - a_{k-1})²`, steering change `(delta_k - delta_{k-1})²`)
///   is the discrete form of `∫ (da/dt)² dt ≈ Σ_k (Δa_k / tau_k)² tau_k = Σ_k Δa_k² / tau_k`,
///   `tau_k` the time between the two controls' midpoints, `(dt_{k-1} + dt_k) / 2`; on the
///   uniform grid that is `Σ Δa² / dt`, so relative to it `change = dt_0 / tau_k =
///   2 dt_0 / (dt_{k-1} + dt_k)` (for `k = 0` against the previously applied control, held
///   for one control period: 1). A change spread over a longer interval is the same rate of
///   change, and costs less per step.
///
/// On a uniform grid (explicit or not) both are exactly 1.0 (`dt / dt`, `2 dt / (dt + dt)`
/// round to 1 exactly), so its numbers are bit-identical to the unweighted sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageWeights {
    /// Weight of the running terms of stage `k`: `dt_k / dt_0`.
    pub running: f64,
    /// Weight of the change terms between `u_{k-1}` and `u_k`: `2 dt_0 / (dt_{k-1} + dt_k)`
    /// (1 for `k = 0`).
    pub change: f64,
}

/// Writes the [`StageWeights`] of every stage of `intervals` into `out` (cleared first).
pub(crate) fn fill_stage_weights(intervals: &[f64], out: &mut Vec<StageWeights>) {
    out.clear();
    let Some(&dt0) = intervals.first() else {
        return;
    };
    out.extend(intervals.iter().enumerate().map(|(k, &dt)| StageWeights {
        running: dt / dt0,
        change: if k == 0 {
            1.0
        } else {
            2.0 * dt0 / (intervals[k - 1] + dt)
        },
    }));
}

/// Where a grid time falls on a grid: between steps `i` and `i + 1`, a fraction `theta` of the
/// way (`theta` in `[0, 1)`; `i = N`, `theta = 0` at or beyond the last step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPoint {
    /// The step at or before the time.
    pub i: usize,
    /// How far towards step `i + 1`, in `[0, 1)`.
    pub theta: f64,
}

/// Locates `t` (s) on the grid with steps at `times` (`t_0..t_N`, increasing). A time within
/// `1e-9` of a step's (relative to the first interval) is that step, so shifting a uniform
/// grid by whole intervals lands on its steps exactly.
pub fn locate(times: &[f64], t: f64) -> GridPoint {
    let n = times.len().saturating_sub(1);
    let tol = 1e-9 * times.get(1).map_or(1.0, |t1| t1 - times[0]).abs();
    if n == 0 || t >= times[n] - tol {
        return GridPoint { i: n, theta: 0.0 };
    }
    if t <= times[0] + tol {
        return GridPoint { i: 0, theta: 0.0 };
    }
    // The last step at or before t (within the tolerance).
    let i = times.partition_point(|&ti| ti <= t + tol) - 1;
    let i = i.min(n - 1);
    let span = times[i + 1] - times[i];
    let theta = ((t - times[i]) / span).clamp(0.0, 1.0);
    if theta < 1e-9 {
        GridPoint { i, theta: 0.0 }
    } else {
        GridPoint { i, theta }
    }
}

/// A stage-indexed quantity at a [`GridPoint`]: linear between steps `i` and `i + 1`.
fn lerp(a: &[f64], b: &[f64], theta: f64, out: &mut [f64]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = if theta == 0.0 {
            *x
        } else {
            x + theta * (y - x)
        };
    }
}

/// The previous solution `prev` on a grid with steps at `times` (`t_0..t_N`) moved on by
/// `shift` seconds, written into `out` (both [`Layout::num_variables`] long; otherwise
/// nothing is written and `false` is returned): the new step `k` takes the previous plan at
/// `t_k + shift` — states (and the slacks of steps `k >= 1`) interpolated linearly between the
/// two previous steps around it, the control held at that time (piecewise constant) — and
/// beyond the previous plan's end its last state and control. On a uniform grid shifted by
/// one interval this is [`Layout::shift_guess`].
pub fn resample_guess(
    layout: &Layout,
    times: &[f64],
    shift: f64,
    prev: &[f64],
    out: &mut [f64],
) -> bool {
    let n = layout.num_variables();
    let horizon = layout.horizon();
    if prev.len() != n || out.len() != n || times.len() != horizon + 1 {
        return false;
    }
    for k in 0..=horizon {
        let p = locate(times, times[k] + shift);
        let next = (p.i + 1).min(horizon);
        lerp(
            &prev[layout.state_range(p.i)],
            &prev[layout.state_range(next)],
            p.theta,
            &mut out[layout.state_range(k)],
        );
        if k < horizon {
            let held = p.i.min(horizon - 1);
            out[layout.control_range(k)].copy_from_slice(&prev[layout.control_range(held)]);
        }
        if let (Some(to), Some(a)) = (layout.slack_index(k), layout.slack_index(p.i.max(1))) {
            let b = layout.slack_index(next.max(1)).unwrap_or(a);
            out[to] = prev[a] + p.theta * (prev[b] - prev[a]);
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_weights_are_exactly_one() {
        for dt in [0.075, 0.1, 0.3, 1.0 / 3.0, 0.0123] {
            let mut w = Vec::new();
            fill_stage_weights(&[dt; 7], &mut w);
            assert!(
                w.iter().all(|s| s.running == 1.0 && s.change == 1.0),
                "{dt}"
            );
        }
    }

    #[test]
    fn graded_weights_follow_the_intervals() {
        let mut w = Vec::new();
        fill_stage_weights(&[0.1, 0.1, 0.3], &mut w);
        assert!((w[2].running - 3.0).abs() < 1e-15);
        assert!((w[2].change - 0.5).abs() < 1e-15);
        assert_eq!(w[1].change, 1.0);
    }

    #[test]
    fn a_grid_time_locates_its_step_exactly() {
        let g = TimeGrid::Uniform { dt: 0.075 };
        let mut times = Vec::new();
        g.fill_times(30, &mut times);
        for k in 0..30 {
            let p = locate(&times, times[k] + 0.075);
            assert_eq!(
                p,
                GridPoint {
                    i: k + 1,
                    theta: 0.0
                }
            );
        }
        let p = locate(&[0.0, 0.1, 0.3], 0.2);
        assert_eq!(p.i, 1);
        assert!((p.theta - 0.5).abs() < 1e-12);
        assert_eq!(
            locate(&[0.0, 0.1, 0.3], 7.0),
            GridPoint { i: 2, theta: 0.0 }
        );
    }

    #[test]
    fn resampling_by_one_interval_of_a_uniform_grid_is_the_shift() {
        let layout = Layout::new(5, 4, 2, &[]).with_corridor_slacks(true);
        let prev: Vec<f64> = (0..layout.num_variables())
            .map(|i| i as f64 * 0.37)
            .collect();
        let mut times = Vec::new();
        TimeGrid::Uniform { dt: 0.2 }.fill_times(5, &mut times);
        let (mut a, mut b) = (vec![0.0; prev.len()], vec![0.0; prev.len()]);
        assert!(layout.shift_guess(&prev, &mut a));
        assert!(resample_guess(&layout, &times, 0.2, &prev, &mut b));
        assert_eq!(a, b);
    }

    #[test]
    fn json_takes_dt_or_intervals() {
        #[derive(Deserialize)]
        struct Holder {
            #[serde(flatten)]
            grid: TimeGrid,
        }
        let h: Holder = serde_json_like(r#"{"dt": 0.5}"#);
        assert_eq!(h.grid, TimeGrid::Uniform { dt: 0.5 });
        fn serde_json_like<T: for<'a> Deserialize<'a>>(s: &str) -> T {
            serde_json::from_str(s).unwrap()
        }
        let h: Holder = serde_json_like(r#"{"intervals": [0.1, 0.2]}"#);
        assert_eq!(h.grid, TimeGrid::Intervals(vec![0.1, 0.2]));
        assert!(serde_json::from_str::<Holder>(r#"{"dt": 0.1, "intervals": [0.1]}"#).is_err());
        assert!(serde_json::from_str::<Holder>(r#"{}"#).is_err());
    }

    #[test]
    fn validation_names_the_stage_and_value() {
        let g = TimeGrid::Intervals(vec![0.1, -0.2, 0.3]);
        assert_eq!(
            g.validate(3),
            Err(DataError::InvalidInterval { k: 1, value: -0.2 })
        );
        assert_eq!(
            g.validate(4),
            Err(DataError::IntervalCount {
                expected: 4,
                found: 3
            })
        );
        assert!(TimeGrid::Uniform { dt: f64::NAN }.validate(3).is_err());
    }
}
