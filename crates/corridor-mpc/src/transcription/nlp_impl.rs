//! The [`Nlp`] implementation: bounds, starting point, values and the derivative entry
//! points (their bodies are in [`super::jacobian`] and [`super::hessian`]).

use super::structure::ctrl_global;
use super::MpcTranscription;
use crate::ad::Dual;
use crate::{EvalError, Nlp, SparsityPattern};
use corridor_api::evaluate_postfix_with;
use corridor_models::{rk4_step, VehicleModel, NU};

/// The index of the first entry that is NaN or infinite.
fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|v| !v.is_finite())
}

/// The error for a slice `name` of the wrong length.
fn length_error(what: &'static str, name: &str, expected: usize, found: usize) -> EvalError {
    EvalError::new(
        what,
        format!("{name} has {found} entries, expected {expected}"),
    )
}

impl<M: VehicleModel, const NS: usize> Nlp for MpcTranscription<M, NS> {
    fn num_variables(&self) -> usize {
        self.layout.num_variables()
    }

    fn num_constraints(&self) -> usize {
        self.layout.num_constraints()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for (dst, src) in [(lower, &self.x_lower), (upper, &self.x_upper)] {
            let n = dst.len().min(src.len());
            dst[..n].copy_from_slice(&src[..n]);
        }
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let eq = self.layout.initial_rows().start..self.layout.all_dynamics_rows().end;
        for (row, (l, u)) in lower.iter_mut().zip(upper.iter_mut()).enumerate() {
            *l = if eq.contains(&row) {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            *u = 0.0;
        }
        // Model-owned rows: two-sided, in their own units (m/s², rad).
        let limits = self.model.limits();
        let mut set = |row: usize, bound: f64| {
            if let (Some(l), Some(u)) = (lower.get_mut(row), upper.get_mut(row)) {
                (*l, *u) = (-bound, bound);
            }
        };
        if let Some(a_max) = limits.lateral_accel_limit() {
            for row in self.layout.all_lateral_accel_rows() {
                set(row, a_max);
            }
        }
        if let Some(rate) = limits.steer_rate_limit() {
            for (k, row) in self.layout.all_steer_rate_rows().enumerate() {
                // Without a previously applied control, u_0's steering is free.
                let free = k == 0 && self.previous.is_none();
                set(
                    row,
                    if free {
                        f64::INFINITY
                    } else {
                        rate * self.intervals[k]
                    },
                );
            }
        }
    }

    fn initial_point(&self, x: &mut [f64]) {
        let n = x.len().min(self.guess.len());
        x[..n].copy_from_slice(&self.guess[..n]);
    }

    fn objective(&mut self, w: &[f64]) -> Result<f64, EvalError> {
        self.check_len("objective", w)?;
        let mut total = 0.0;
        for (i, st) in self.steps.iter().enumerate() {
            let vel = self.velocity_f64(w, i + 1);
            total += self.state_objective(&self.api_f64(w, i + 1), vel, st);
        }
        for k in 0..self.layout.horizon() {
            total += self.control_objective(k, self.prev_control(w, k), self.control(w, k));
        }
        total += self.penalty * w[self.layout.slack_range()].iter().sum::<f64>();
        if !total.is_finite() {
            return Err(EvalError::new("objective", format!("J = {total}")));
        }
        Ok(total)
    }

    fn objective_gradient(&mut self, w: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        self.check_len("gradient", w)?;
        if grad.len() != w.len() {
            return Err(length_error("gradient", "gradient", w.len(), grad.len()));
        }
        grad.fill(0.0);
        for (i, st) in self.steps.iter().enumerate() {
            let k = i + 1;
            // The stage's control enters through the velocity (k < N).
            let (z, u) = self.seed(w, k, Dual::<NS>::variable);
            let vel = self.stage_velocity(k, &z, &u);
            let l = self.state_objective(&self.model.api_array(&z), vel, st);
            let s = self.layout.state_index(k);
            let inputs = if k < self.layout.horizon() {
                M::NX + NU
            } else {
                M::NX
            };
            for j in 0..inputs {
                grad[s + j] += l.eps[j];
            }
        }
        for k in 0..self.layout.horizon() {
            let u = self.control(w, k);
            let cur = [Dual::<4>::variable(u[0], 2), Dual::variable(u[1], 3)];
            let prev = self
                .prev_control(w, k)
                .map(|p| [Dual::<4>::variable(p[0], 0), Dual::variable(p[1], 1)]);
            let l = self.control_objective(k, prev, cur);
            for (local, &d) in l.eps.iter().enumerate() {
                if let Some(gi) = ctrl_global(&self.layout, k, local) {
                    grad[gi] += d;
                }
            }
        }
        let penalty = self.penalty;
        grad[self.layout.slack_range()].fill(penalty);
        if let Some(i) = first_non_finite(grad) {
            return Err(EvalError::new(
                "gradient",
                format!("entry {i} is {}", grad[i]),
            ));
        }
        Ok(())
    }

    fn constraints(&mut self, w: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.check_len("constraints", w)?;
        let m = self.layout.num_constraints();
        if g.len() != m {
            return Err(length_error("constraints", "g", m, g.len()));
        }
        let nx = M::NX;
        let s0 = self.layout.state_index(0);
        for i in 0..nx {
            g[i] = w[s0 + i] - self.z_init[i];
        }
        for k in 0..self.layout.horizon() {
            let s = self.layout.state_index(k);
            let z = M::vector(|i| w[s + i]);
            let f = rk4_step(&self.model, &z, &self.control(w, k), self.intervals[k]);
            let next = self.layout.state_index(k + 1);
            let rows = self.layout.dynamics_rows(k);
            for (i, fi) in f.as_ref().iter().enumerate() {
                g[rows.start + i] = w[next + i] - fi;
            }
        }
        let first_user = self.layout.all_user_rows().start;
        for (i, st) in self.steps.iter().enumerate() {
            let k = i + 1;
            let p = self.api_f64(w, k);
            let rows = self.layout.corridor_rows(k);
            let slack = self.layout.slack_index(k).map_or(0.0, |i| w[i]);
            for (r, row) in rows.enumerate() {
                g[row] = self.corridor_row_at(&p, st, r) - slack;
            }
            for c in self.user_programs(k) {
                let ops = &self.user.ops[self.user.programs[c].clone()];
                g[first_user + c] =
                    evaluate_postfix_with(ops, &p, &mut self.scratch.stack_f64).unwrap_or(f64::NAN);
            }
        }
        for k in 0..self.layout.horizon() {
            let rows = self.layout.lateral_accel_rows(k);
            if !rows.is_empty() {
                let s = self.layout.state_index(k);
                let z = M::vector(|i| w[s + i]);
                let u = self.control(w, k);
                let f = rk4_step(&self.model, &z, &u, self.intervals[k]);
                g[rows.start] = self.model.lateral_accel(&z, &u);
                g[rows.start + 1] = self.model.lateral_accel(&f, &u);
            }
            if let Some(row) = self.layout.steer_rate_row(k) {
                g[row] = self.control(w, k)[1] - self.prev_steer(w, k);
            }
        }
        if let Some(row) = first_non_finite(g) {
            return Err(EvalError::new(
                "constraints",
                format!(
                    "{} is {:e}",
                    crate::layout::describe_row(&self.layout, row),
                    g[row]
                ),
            ));
        }
        Ok(())
    }

    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.structure.jacobian
    }

    fn jacobian_values(&mut self, w: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.check_len("jacobian", w)?;
        let nnz = self.structure.jacobian.nnz();
        if values.len() != nnz {
            return Err(length_error("jacobian", "values", nnz, values.len()));
        }
        let written = self.fill_jacobian(w, values);
        debug_assert_eq!(written, nnz);
        if let Some(i) = first_non_finite(values) {
            let (r, c) = (
                self.structure.jacobian.rows()[i],
                self.structure.jacobian.cols()[i],
            );
            return Err(EvalError::new(
                "jacobian",
                format!(
                    "entry ({r}, {c}) of {} is {:e}",
                    crate::layout::describe_row(&self.layout, r),
                    values[i]
                ),
            ));
        }
        Ok(())
    }

    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.structure.hessian
    }

    fn hessian_values(
        &mut self,
        w: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_len("hessian", w)?;
        let m = self.layout.num_constraints();
        if lambda.len() != m {
            return Err(length_error("hessian", "lambda", m, lambda.len()));
        }
        let nnz = self.structure.hessian.nnz();
        if values.len() != nnz {
            return Err(length_error("hessian", "values", nnz, values.len()));
        }
        self.fill_hessian(w, sigma, lambda, values);
        if let Some(i) = first_non_finite(values) {
            let (r, c) = (
                self.structure.hessian.rows()[i],
                self.structure.hessian.cols()[i],
            );
            return Err(EvalError::new(
                "hessian",
                format!("entry ({r}, {c}) is {}", values[i]),
            ));
        }
        Ok(())
    }
}
