//! The Jacobian values, in the pattern's row order (see [`super::structure`]): each row
//! group's stage functions on [`Dual`] over the inputs its pattern lists.

use super::structure::bits;
use super::MpcTranscription;
use crate::ad::Dual;
use corridor_api::evaluate_postfix_with;
use corridor_models::{rk4_step, VehicleModel};

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// Fills the Jacobian values at `w` (`values` has the pattern's length, checked by the
    /// caller); returns how many entries were written.
    pub(super) fn fill_jacobian(&mut self, w: &[f64], values: &mut [f64]) -> usize {
        let nx = M::NX;
        for v in values.iter_mut().take(nx) {
            *v = 1.0;
        }
        let mut at = nx;
        at = self.dynamics_jacobian(w, values, at);
        at = self.corridor_jacobian(w, values, at);
        at = self.user_jacobian(w, values, at);
        at = self.lateral_accel_jacobian(w, values, at);
        self.steer_rate_jacobian(values, at)
    }

    /// The dynamics rows `z_{k+1} - F(z_k, u_k)` from entry `at`; returns the next entry.
    fn dynamics_jacobian(&self, w: &[f64], values: &mut [f64], mut at: usize) -> usize {
        for k in 0..self.layout.horizon() {
            let (z, u) = self.seed(w, k, Dual::<NS>::variable);
            let f = rk4_step(&self.model, &z, &u, self.intervals[k]);
            for (fi, &dep) in f.as_ref().iter().zip(&self.structure.dyn_deps) {
                values[at] = 1.0;
                at += 1;
                for j in bits(dep) {
                    values[at] = -fi.eps[j];
                    at += 1;
                }
            }
        }
        at
    }

    /// Stage `k`'s model state seeded as AD inputs, its control (if any) as constants.
    fn seed_state(&self, w: &[f64], k: usize) -> M::Vector<Dual<NS>> {
        let (z, _) = self.seed(w, k, |v, j| {
            if j < M::NX {
                Dual::<NS>::variable(v, j)
            } else {
                Dual::constant(v)
            }
        });
        z
    }

    /// The corridor rows (and their slack entries) from entry `at`; returns the next entry.
    fn corridor_jacobian(&self, w: &[f64], values: &mut [f64], mut at: usize) -> usize {
        let corridor_dep = self.structure.corridor_dep;
        let soft = self.layout.has_corridor_slacks();
        for (i, st) in self.steps.iter().enumerate() {
            let p = self.model.api_array(&self.seed_state(w, i + 1));
            for row in 0..2 * self.layout.corridor_points_per_side() {
                let r = self.corridor_row_at(&p, st, row);
                for j in bits(corridor_dep) {
                    values[at] = r.eps[j];
                    at += 1;
                }
                if soft {
                    // d(row)/d(s_k) = -1.
                    values[at] = -1.0;
                    at += 1;
                }
            }
        }
        at
    }

    /// The user rows from entry `at`; returns the next entry.
    fn user_jacobian(&mut self, w: &[f64], values: &mut [f64], mut at: usize) -> usize {
        for k in 1..=self.layout.horizon() {
            let programs = self.user_programs(k);
            if programs.is_empty() {
                continue;
            }
            let p = self.model.api_array(&self.seed_state(w, k));
            for c in programs {
                let ops = &self.user.ops[self.user.programs[c].clone()];
                let gk = evaluate_postfix_with(ops, &p, &mut self.scratch.stack_dual)
                    .unwrap_or(Dual::constant(f64::NAN));
                for j in bits(self.user.traces[c].dep) {
                    values[at] = gk.eps[j];
                    at += 1;
                }
            }
        }
        at
    }

    /// The lateral-acceleration rows (start and end of each interval) from entry `at`;
    /// returns the next entry.
    fn lateral_accel_jacobian(&self, w: &[f64], values: &mut [f64], mut at: usize) -> usize {
        if self.layout.lateral_accel_rows(0).is_empty() {
            return at;
        }
        for k in 0..self.layout.horizon() {
            let (z, u) = self.seed(w, k, Dual::<NS>::variable);
            let f = rk4_step(&self.model, &z, &u, self.intervals[k]);
            let ends = [
                self.model.lateral_accel(&z, &u),
                self.model.lateral_accel(&f, &u),
            ];
            for (a, &dep) in ends.iter().zip(&self.structure.lateral_dep) {
                for j in bits(dep) {
                    values[at] = a.eps[j];
                    at += 1;
                }
            }
        }
        at
    }

    /// The steering-rate rows `delta_k - delta_{k-1}` from entry `at`; returns the next
    /// entry.
    fn steer_rate_jacobian(&self, values: &mut [f64], mut at: usize) -> usize {
        for k in 0..self.layout.horizon() {
            if self.layout.steer_rate_row(k).is_some() {
                if k >= 1 {
                    values[at] = -1.0;
                    at += 1;
                }
                values[at] = 1.0;
                at += 1;
            }
        }
        at
    }
}
