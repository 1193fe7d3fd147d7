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
                if self.settings.rolled_out_warm_start {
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
        let n_steps = self.settings.horizon;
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
                shift_multipliers(t.layout(), prev, user_counts, out)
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
        for k in 0..=self.settings.horizon {
            let s = speed * k as f64 * self.settings.dt;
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
