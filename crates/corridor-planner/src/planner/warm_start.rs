//! The warm start: the initial guess sized to the problem, the previous solution (or the
//! last time-limited iterate) shifted by one step, the cold guess when there is none, and the
//! previous multipliers shifted likewise.

use super::sample::{guarded, Callables};
use super::{Previous, TrajectoryPlanner};
use crate::plan::PlanError;
use corridor_api::State;
use corridor_models::{VehicleModel, NU};
use corridor_mpc::Layout;
use corridor_nlp::Multipliers;

/// Where this step's primal guess came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum GuessSource {
    /// The previous optimal solution, or the last iterate of a time-limited solve, shifted
    /// by one step.
    Shifted,
    /// The corridor's centre line (no solution of the same size to shift).
    Cold,
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Fills `self.guess` for this step: shifted when there is something to shift, else
    /// cold, with `z_0` set to the measured model state `z0`.
    pub(super) fn prepare_guess(
        &mut self,
        z0: &M::Vector<f64>,
        state: &State,
        callables: &Callables<'_>,
    ) -> Result<GuessSource, PlanError> {
        let n = self.num_variables();
        self.guess.resize(n, 0.0);
        let from = self.previous.as_ref().map(|p| &p.w).or(self.seed.as_ref());
        let shifted = match (from, &self.transcription) {
            (Some(w), Some(t)) if w.len() == n => {
                if !self.data.grid.is_uniform() {
                    t.resample_guess(w, self.settings.dt(), &mut self.guess)
                } else if self.settings.rolled_out_warm_start {
                    t.shift_guess(w, &mut self.guess)
                } else {
                    t.layout().shift_guess(w, &mut self.guess)
                }
            }
            _ => false,
        };
        if !shifted {
            self.cold_guess(state, callables)?;
        }
        self.guess[..M::NX].copy_from_slice(z0.as_ref());
        Ok(if shifted {
            GuessSource::Shifted
        } else {
            GuessSource::Cold
        })
    }

    /// The number of variables of this step's problem (the transcription's layout when it
    /// has this shape: `Layout::new` allocates).
    fn num_variables(&self) -> usize {
        let n_steps = self.settings.horizon.steps();
        let soft = self.settings.formulation.corridor().is_soft();
        match &self.transcription {
            Some(t)
                if t.layout().horizon() == n_steps && t.layout().has_corridor_slacks() == soft =>
            {
                t.layout().num_variables()
            }
            _ => Layout::new(n_steps, M::NX, NU, &[])
                .with_corridor_slacks(soft)
                .num_variables(),
        }
    }

    /// Writes the warm start's multipliers into `out`: the previous solve's shifted by one
    /// step when the primal guess was shifted too and the user constraints per step
    /// (`user_counts`) line up; `false` (and `out` unspecified) otherwise.
    pub(super) fn shift_warm_multipliers(
        &self,
        guess: GuessSource,
        user_counts: &[usize],
        out: &mut Multipliers,
    ) -> bool {
        match (&self.previous, &self.transcription) {
            (Some(prev), Some(t)) if guess == GuessSource::Shifted => {
                if self.data.grid.is_uniform() {
                    shift_multipliers(t.layout(), prev, user_counts, out)
                } else {
                    resample_multipliers(t, self.settings.dt(), prev, user_counts, out)
                }
            }
            _ => false,
        }
    }

    /// The cold-start guess: the corridor's centre line travelled at the current speed (at
    /// least the desired speed at step 1), zero controls.
    fn cold_guess(&mut self, state: &State, callables: &Callables<'_>) -> Result<(), PlanError> {
        let v_des = guarded("desired_speed", 1, || {
            callables.desired_speed.desired_speed(state.x, state.y, 1)
        })?;
        let v_des = if v_des.is_finite() {
            v_des.max(0.0)
        } else {
            0.0
        };
        let speed = state
            .v
            .max(v_des)
            .max(self.settings.cold_start_min_speed_mps);
        let stride = M::NX + NU;
        self.guess.fill(0.0);
        for k in 0..=self.settings.horizon.steps() {
            let s = match self.data.grid {
                corridor_mpc::TimeGrid::Uniform { dt } => speed * k as f64 * dt,
                _ => speed * self.times[k],
            };
            let c = guarded("driveable_corridor", k.max(1), || {
                callables.corridor.driveable_corridor(state.x, state.y, s)
            })?;
            c.validate(k.max(1))?;
            let zk = self
                .model
                .model_state(&State::new(c.center_x, c.center_y, c.heading, speed));
            self.guess[k * stride..k * stride + M::NX].copy_from_slice(zk.as_ref());
        }
        Ok(())
    }
}

/// Writes into `out` the previous multipliers shifted by one step, like the primal guess
/// (resizing `out`'s vectors, which allocates only when they grow); `false` (and `out`
/// unspecified) when the number of user constraints per step does not line up.
fn shift_multipliers(
    layout: &Layout,
    prev: &Previous,
    user_counts: &[usize],
    out: &mut Multipliers,
) -> bool {
    let n = layout.num_variables();
    let m = layout.num_constraints();
    let pm = &prev.multipliers;
    if pm.g.len() != m || pm.x_lower.len() != n || pm.x_upper.len() != n {
        return false;
    }
    let horizon = layout.horizon();
    // User counts must match shifted: step k now has what step k + 1 had.
    let shifted_ok = user_counts.len() == horizon
        && prev.user_counts.len() == horizon
        && (1..horizon).all(|k| user_counts[k - 1] == prev.user_counts[k])
        && user_counts[horizon - 1] == prev.user_counts[horizon - 1];
    if !shifted_ok {
        return false;
    }
    for (v, len) in [
        (&mut out.g, m),
        (&mut out.x_lower, n),
        (&mut out.x_upper, n),
    ] {
        v.clear();
        v.resize(len, 0.0);
    }
    layout.shift_guess(&pm.x_lower, &mut out.x_lower);
    layout.shift_guess(&pm.x_upper, &mut out.x_upper);
    out.g[layout.initial_rows()].copy_from_slice(&pm.g[layout.initial_rows()]);
    for k in 0..horizon {
        let from = (k + 1).min(horizon - 1);
        out.g[layout.dynamics_rows(k)].copy_from_slice(&pm.g[layout.dynamics_rows(from)]);
    }
    for k in 1..=horizon {
        let from = (k + 1).min(horizon);
        out.g[layout.corridor_rows(k)].copy_from_slice(&pm.g[layout.corridor_rows(from)]);
        out.g[layout.user_rows(k)].copy_from_slice(&pm.g[layout.user_rows(from)]);
    }
    // Model-owned rows of stage k = 0..N-1 take stage k + 1's, the last repeated.
    for k in 0..horizon {
        let from = (k + 1).min(horizon - 1);
        let (to, src) = (
            layout.lateral_accel_rows(k),
            layout.lateral_accel_rows(from),
        );
        out.g[to].copy_from_slice(&pm.g[src]);
        if let (Some(to), Some(src)) = (layout.steer_rate_row(k), layout.steer_rate_row(from)) {
            out.g[to] = pm.g[src];
        }
    }
    true
}

/// [`shift_multipliers`] on a non-uniform grid: each new stage `k` takes the previous
/// multipliers at its time plus the control period `shift` (s), interpolated linearly between
/// the two previous stages around it (bounds' multipliers as the primal guess,
/// [`corridor_mpc::resample_guess`]); `false` (and `out` unspecified) when a stage's user
/// constraints do not line up with those of the stages it is interpolated from.
fn resample_multipliers<M: VehicleModel, const NS: usize>(
    t: &corridor_mpc::MpcTranscription<M, NS>,
    shift: f64,
    prev: &Previous,
    user_counts: &[usize],
    out: &mut Multipliers,
) -> bool {
    let layout = t.layout();
    let (n, m) = (layout.num_variables(), layout.num_constraints());
    let pm = &prev.multipliers;
    let horizon = layout.horizon();
    if pm.g.len() != m
        || pm.x_lower.len() != n
        || pm.x_upper.len() != n
        || user_counts.len() != horizon
        || prev.user_counts.len() != horizon
    {
        return false;
    }
    let times = t.times();
    let at: Vec<corridor_mpc::GridPoint> = (0..=horizon)
        .map(|k| corridor_mpc::locate(times, times[k] + shift))
        .collect();
    // Step k = 1..=N's user rows come from steps i and i + 1 (clamped to N).
    let lines_up = (1..=horizon).all(|k| {
        let p = at[k];
        let next = (p.i + 1).min(horizon);
        let count = user_counts[k - 1];
        prev.user_counts[p.i.max(1) - 1] == count
            && (p.theta == 0.0 || prev.user_counts[next - 1] == count)
    });
    if !lines_up {
        return false;
    }
    for (v, len) in [
        (&mut out.g, m),
        (&mut out.x_lower, n),
        (&mut out.x_upper, n),
    ] {
        v.clear();
        v.resize(len, 0.0);
    }
    corridor_mpc::resample_guess(layout, times, shift, &pm.x_lower, &mut out.x_lower);
    corridor_mpc::resample_guess(layout, times, shift, &pm.x_upper, &mut out.x_upper);
    let g = &mut out.g;
    g[layout.initial_rows()].copy_from_slice(&pm.g[layout.initial_rows()]);
    let lerp = |g: &mut [f64],
                to: std::ops::Range<usize>,
                a: std::ops::Range<usize>,
                b: std::ops::Range<usize>,
                theta: f64| {
        for ((o, x), y) in g[to].iter_mut().zip(&pm.g[a]).zip(&pm.g[b]) {
            *o = x + theta * (y - x);
        }
    };
    for (k, &p) in at.iter().enumerate().take(horizon) {
        // Stage-indexed rows of stage k: from stages i and i + 1, clamped to N - 1.
        let (i, j) = (p.i.min(horizon - 1), (p.i + 1).min(horizon - 1));
        lerp(
            g,
            layout.dynamics_rows(k),
            layout.dynamics_rows(i),
            layout.dynamics_rows(j),
            p.theta,
        );
        lerp(
            g,
            layout.lateral_accel_rows(k),
            layout.lateral_accel_rows(i),
            layout.lateral_accel_rows(j),
            p.theta,
        );
        if let (Some(to), Some(a), Some(b)) = (
            layout.steer_rate_row(k),
            layout.steer_rate_row(i),
            layout.steer_rate_row(j),
        ) {
            g[to] = pm.g[a] + p.theta * (pm.g[b] - pm.g[a]);
        }
    }
    for (k, &p) in at.iter().enumerate().skip(1) {
        // Step-indexed rows of step k: from steps i and i + 1, clamped to 1..=N.
        let (i, j) = (p.i.clamp(1, horizon), (p.i + 1).clamp(1, horizon));
        lerp(
            g,
            layout.corridor_rows(k),
            layout.corridor_rows(i),
            layout.corridor_rows(j),
            p.theta,
        );
        // (A step between two others takes their user rows only when both line up, checked
        // above; at a step itself, its own.)
        let b = if p.theta == 0.0 {
            layout.user_rows(i)
        } else {
            layout.user_rows(j)
        };
        lerp(g, layout.user_rows(k), layout.user_rows(i), b, p.theta);
    }
    true
}
