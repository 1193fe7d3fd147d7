//! The starting point: the default guess (a rollout of the model), the initial state, the
//! MPC warm start by shifting, and the soft corridor's slacks fitted to a guess.

use super::cost::corridor_row;
use super::MpcTranscription;
use crate::data::{validate_guess, DataError, ProblemData};
use crate::layout::Layout;
use corridor_models::{rk4_step, VehicleModel, NU};

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// Sets the starting point (e.g. the previous solution shifted by one step, see
    /// [`Layout::shift_guess`]). With a soft corridor each slack is raised, where needed, to
    /// the guessed position's distance outside the corridor (so the guess satisfies the
    /// softened rows); slacks are never lowered.
    ///
    /// # Errors
    /// [`DataError::GuessLength`] or [`DataError::NonFiniteGuess`]; the guess is then
    /// unchanged.
    pub fn set_initial_guess(&mut self, w: &[f64]) -> Result<(), DataError> {
        validate_guess(w, self.layout.num_variables())?;
        self.guess.copy_from_slice(w);
        let mut guess = std::mem::take(&mut self.guess);
        self.lift_slacks(&mut guess, false);
        self.guess = guess;
        Ok(())
    }

    /// The MPC warm start from the previous solution `prev`: [`Layout::shift_guess`] (every
    /// stage moved one step earlier, the last control repeated), with the new last state
    /// rolled out through the model, `z_N = F(z_{N-1}, u_{N-1})` (the RK4 step of the
    /// dynamics rows), instead of repeating `z_N` — which would violate the last dynamics row
    /// by a whole step's motion (`v dt`, 0.75 m at 10 m/s) and make the first Newton step
    /// that large. The shifted guess then satisfies every dynamics row `prev` satisfied
    /// (on a uniform grid; on a non-uniform one see [`MpcTranscription::resample_guess`]).
    /// `prev` and `out` must have [`Layout::num_variables`] entries (otherwise nothing is
    /// written and `false` is returned). A rollout outside the state bounds (braking to a
    /// stop: the repeated deceleration would take the speed below zero) or not finite keeps
    /// the repeated `z_N` (rolling out through the bounds left the blocked-obstacle stop of
    /// `tests/infeasible_situations.rs` creeping).
    pub fn shift_guess(&self, prev: &[f64], out: &mut [f64]) -> bool {
        if !self.layout.shift_guess(prev, out) {
            return false;
        }
        self.roll_out_last_state(out);
        true
    }

    /// The MPC warm start on a non-uniform grid: the previous solution `prev` at each step's
    /// time moved on by `shift` seconds (the control period), [`crate::resample_guess`] on this
    /// problem's grid, with the new last state rolled out through the model as
    /// [`MpcTranscription::shift_guess`] does (`z_N = F(z_{N-1}, u_{N-1})` over `dt_{N-1}`:
    /// `z_{N-1}` is the previous plan at `t_{N-1} + shift`, so `z_N` is at `t_N + shift`,
    /// beyond the previous plan's end). On a uniform grid shifted by one interval it is
    /// [`MpcTranscription::shift_guess`]. `false` (nothing written) for wrong lengths.
    pub fn resample_guess(&self, prev: &[f64], shift: f64, out: &mut [f64]) -> bool {
        if !crate::grid::resample_guess(&self.layout, &self.times, shift, prev, out) {
            return false;
        }
        self.roll_out_last_state(out);
        true
    }

    /// The time of each step `t_0 = 0, …, t_N`, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Replaces the last state of `out` by the RK4 step from the one before under the last
    /// control, when that stays within the state bounds and is finite.
    fn roll_out_last_state(&self, out: &mut [f64]) {
        let horizon = self.layout.horizon();
        if horizon == 0 {
            return;
        }
        let z = M::vector(|i| out[self.layout.state_index(horizon - 1) + i]);
        let c = self.layout.control_index(horizon - 1);
        let next = rk4_step(
            &self.model,
            &z,
            &[out[c], out[c + 1]],
            self.intervals[horizon - 1],
        );
        let r = self.layout.state_range(horizon);
        let within = next
            .as_ref()
            .iter()
            .zip(&self.x_lower[r.clone()])
            .zip(&self.x_upper[r.clone()])
            .all(|((v, lo), up)| v.is_finite() && lo <= v && v <= up);
        if within {
            out[r].copy_from_slice(next.as_ref());
        }
    }

    /// The corridor excess of step `k = 1..=N` at `w`: how far the footprint's points lie
    /// outside the step's corridor, the largest corridor row or 0, m.
    pub(super) fn step_excess(&self, w: &[f64], k: usize) -> f64 {
        let p = self.api_f64(w, k);
        let st = &self.steps[k - 1];
        (0..self.layout.corridor_rows(k).len())
            .map(|r| self.corridor_row_at(&p, st, r))
            .fold(0.0, f64::max)
    }

    /// Soft corridor: sets each slack `s_k` to the corridor excess of `(x_k, y_k)` (`exact`),
    /// or raises it to at least that (`!exact`). Nothing happens for a hard corridor or a
    /// point of the wrong length.
    fn lift_slacks(&self, w: &mut [f64], exact: bool) {
        if w.len() != self.layout.num_variables() {
            return;
        }
        for k in 1..=self.layout.horizon() {
            if let Some(i) = self.layout.slack_index(k) {
                let e = self.step_excess(w, k);
                w[i] = if exact { e } else { w[i].max(e) };
            }
        }
    }

    /// Soft corridor: sets every slack of `w` to the smallest value the corridor rows allow,
    /// the step's corridor excess (m), e.g. after rolling out controls through the model.
    /// Nothing happens for a hard corridor or a point of the wrong length.
    pub fn fit_slacks(&self, w: &mut [f64]) {
        self.lift_slacks(w, true);
    }
}

/// The default starting point: the given guess, else a rollout of the model from `z_init`
/// with zero control.
pub(super) fn fill_guess<M: VehicleModel>(
    model: &M,
    layout: &Layout,
    data: &ProblemData,
    w: &mut [f64],
) {
    if let Some(g) = &data.initial_guess {
        w.copy_from_slice(g);
    } else {
        let mut z = initial_model_state(model, data);
        let zero = [0.0; NU];
        for k in 0..=layout.horizon() {
            w[layout.state_range(k)].copy_from_slice(z.as_ref());
            if k < layout.horizon() {
                w[layout.control_range(k)].copy_from_slice(&zero);
                z = rk4_step(model, &z, &zero, data.grid.interval(k));
            }
        }
        w[layout.slack_range()].fill(0.0);
    }
    // Soft corridor: slacks at least the guessed positions' corridor excess (as
    // `set_initial_guess` does), so the guess satisfies the softened rows.
    for (i, step) in data.steps.iter().enumerate() {
        if let Some(si) = layout.slack_index(i + 1) {
            let s = layout.state_index(i + 1);
            let p = model.api_array(&M::vector(|j| w[s + j]));
            let [left, right] = step.corridor.boundaries();
            let excess = corridor_row(&p, &left)
                .max(corridor_row(&p, &right))
                .max(0.0);
            w[si] = w[si].max(excess);
        }
    }
}

/// `z_init`: [`ProblemData::initial_model_state`] when given (validated by
/// [`validate_model_state`]), else the model state of the API state.
pub(super) fn initial_model_state<M: VehicleModel>(
    model: &M,
    data: &ProblemData,
) -> M::Vector<f64> {
    match &data.initial_model_state {
        Some(z) if z.len() == M::NX => M::vector(|i| z[i]),
        _ => model.model_state(&data.initial_state),
    }
}

pub(super) fn validate_model_state<M: VehicleModel>(data: &ProblemData) -> Result<(), DataError> {
    let Some(z) = &data.initial_model_state else {
        return Ok(());
    };
    if z.len() != M::NX {
        return Err(DataError::InitialModelStateLength {
            expected: M::NX,
            found: z.len(),
        });
    }
    match z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(DataError::NonFiniteInitialModelState { index, value }),
        None => Ok(()),
    }
}
