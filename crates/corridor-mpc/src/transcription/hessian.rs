//! The Hessian of the Lagrangian, one stage at a time: the stage Lagrangian in parts, each
//! differentiated on second-order duals over only the stage inputs it has curvature in.

use super::cost::{accuracy_cost, lateral_offset, speed_cost, speed_cost_at};
use super::structure::OffsetReduction;
use super::MpcTranscription;
use crate::ad::{Dual2, Dual2Packed};
use crate::data::CorridorFootprint;
use corridor_api::{evaluate_postfix_with, ExprScalar};
use corridor_models::{rk4_step, Scalar, VehicleModel, NU};

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// The dynamics part of the Lagrangian of stage `k < N`, a function of `(z_k, u_k)`:
    /// minus the multipliers times the RK4 step `F(z_k, u_k)` (the `z_{k+1}` part of the
    /// dynamics rows is linear), plus the multipliers times the lateral-acceleration rows
    /// (at the end of the interval through `F`). The steering-rate rows are linear.
    #[inline(always)]
    fn dynamics_lagrangian<S: Scalar>(
        &self,
        z: &M::Vector<S>,
        u: &[S; NU],
        k: usize,
        lambda: &[f64],
    ) -> S {
        let mut lag = S::constant(0.0);
        let f = rk4_step(&self.model, z, u, self.intervals[k]);
        let rows = self.layout.dynamics_rows(k);
        for (i, fi) in f.as_ref().iter().enumerate() {
            lag = lag - *fi * lambda[rows.start + i];
        }
        let lat = self.layout.lateral_accel_rows(k);
        if !lat.is_empty() {
            lag = lag
                + self.model.lateral_accel(z, u) * lambda[lat.start]
                + self.model.lateral_accel(&f, u) * lambda[lat.start + 1];
        }
        lag
    }

    /// The state-cost part of the Lagrangian of stage `k >= 1`, split in two: `sigma` times
    /// the weighted accuracy term ([`Self::accuracy_lagrangian`]), and `sigma` times the
    /// weighted speed term plus the multipliers times the corridor rows
    /// ([`Self::speed_lagrangian`]). Their sum is `sigma` times [`Self::state_objective`] plus
    /// the corridor rows; apart they depend on fewer inputs (the accuracy term on the position
    /// alone).
    #[cfg(test)]
    fn cost_lagrangian<S: Scalar>(
        &self,
        z: &M::Vector<S>,
        u: &[S; NU],
        k: usize,
        sigma: f64,
        lambda: &[f64],
    ) -> (S, S) {
        (
            self.accuracy_lagrangian(z, k, sigma),
            self.speed_lagrangian(z, u, k, sigma, lambda),
        )
    }

    /// `sigma` times the weighted accuracy term of stage `k >= 1`.
    #[inline(always)]
    fn accuracy_lagrangian<S: Scalar>(&self, z: &M::Vector<S>, k: usize, sigma: f64) -> S {
        let p = self.model.api_array(z);
        let st = &self.steps[k - 1];
        accuracy_cost(&p, st) * (self.weights.accuracy * sigma * st.time_weight)
    }

    /// `sigma` times the weighted speed term of stage `k >= 1` (through the dynamics'
    /// velocity when `k < N`) plus the multipliers times the corridor rows (the slack part is
    /// linear).
    #[inline(always)]
    fn speed_lagrangian<S: Scalar>(
        &self,
        z: &M::Vector<S>,
        u: &[S; NU],
        k: usize,
        sigma: f64,
        lambda: &[f64],
    ) -> S {
        let st = &self.steps[k - 1];
        let p = self.model.api_array(z);
        let vel = self.stage_velocity(k, z, u);
        let mut rest = speed_cost(&p, vel, st, self.speed_term)
            * (self.weights.speed * sigma * st.time_weight);
        let rows = self.layout.corridor_rows(k);
        for (r, row) in rows.enumerate() {
            rest = rest + self.corridor_row_at(&p, st, r) * lambda[row];
        }
        rest
    }

    /// The user-constraint part of the Lagrangian of stage `k >= 1`: the multipliers times
    /// the stage's user constraints (functions of `z_k`).
    fn user_lagrangian<S: Scalar + ExprScalar>(
        &self,
        z: &M::Vector<S>,
        k: usize,
        lambda: &[f64],
        stack: &mut Vec<S>,
    ) -> S {
        let p = self.model.api_array(z);
        let mut lag = <S as Scalar>::constant(0.0);
        let first_user = self.layout.all_user_rows().start;
        for c in self.user_programs(k) {
            let ops = &self.user.ops[self.user.programs[c].clone()];
            let gk =
                evaluate_postfix_with(ops, &p, stack).unwrap_or(<S as Scalar>::constant(f64::NAN));
            lag = lag + gk * lambda[first_user + c];
        }
        lag
    }

    /// Adds the Hessian of part `which` (0: accuracy, 1: the rest, see
    /// [`Self::cost_lagrangian`]) of the state-cost part of stage `k >= 1`'s Lagrangian to
    /// `block`, by `Dual2Packed<K, T>` over only that part's Hessian-active inputs
    /// ([`Structure::cost_active`]), as [`Self::add_dynamics_curvature`].
    #[allow(clippy::too_many_arguments)]
    fn add_cost_curvature<const K: usize, const T: usize>(
        &self,
        w: &[f64],
        k: usize,
        which: usize,
        sigma: f64,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) {
        let pos = &self.structure.cost_pos[which];
        let (z, u) = self.seed(w, k, |v, j| Dual2Packed::<K, T>::variable(v, pos[j]));
        let lag = if which == 0 {
            self.accuracy_lagrangian(&z, k, sigma)
        } else {
            self.speed_lagrangian(&z, &u, k, sigma, lambda)
        };
        let active = &self.structure.cost_active[which];
        for (a, &i) in active.iter().enumerate() {
            for (b, &j) in active.iter().enumerate() {
                block[i][j] += lag.hessian(a, b);
            }
        }
    }

    /// Adds the Hessian of the speed part of stage `k >= 1`'s Lagrangian
    /// ([`Self::speed_lagrangian`]) to `block` by `Dual2Packed<K, T>` over the lateral offset
    /// and `r.active` (see [`OffsetReduction`]; `K = 1 + r.active.len()`). Under the
    /// reduction's conditions the corridor rows are affine in the position, so only the body
    /// points' rotation (through the heading, one of `r.active`) has curvature; they are added
    /// with the position held constant.
    fn add_speed_curvature_by_offset<const K: usize, const T: usize>(
        &self,
        r: &OffsetReduction,
        w: &[f64],
        k: usize,
        sigma: f64,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) {
        type D<const K: usize, const T: usize> = Dual2Packed<K, T>;
        let st = &self.steps[k - 1];
        let (z, u) = self.seed(w, k, |v, j| D::<K, T>::variable(v, r.pos[j]));
        let n = D::<K, T>::variable(lateral_offset(&self.api_f64(w, k), st), 0);
        let p = self.model.api_array(&z);
        let vel = self.stage_velocity(k, &z, &u);
        let mut lag = speed_cost_at(n, &p, vel, st, self.speed_term)
            * (self.weights.speed * sigma * st.time_weight);
        if self.footprint != CorridorFootprint::ReferencePoint {
            for (row, index) in self.layout.corridor_rows(k).enumerate() {
                lag = lag + self.corridor_row_at(&p, st, row) * lambda[index];
            }
        }
        for (x, &i) in r.active.iter().enumerate() {
            for (y, &j) in r.active.iter().enumerate() {
                block[i][j] += lag.hessian(x + 1, y + 1);
            }
        }
        let a =
            |i: usize| st.normal[0] * r.position_grad[i][0] + st.normal[1] * r.position_grad[i][1];
        let h_nn = lag.hessian(0, 0);
        for &i in &r.position_inputs {
            let a_i = a(i);
            for &j in &r.position_inputs {
                block[i][j] += a_i * a(j) * h_nn;
            }
            for (y, &j) in r.active.iter().enumerate() {
                let h = a_i * lag.hessian(0, y + 1);
                block[i][j] += h;
                block[j][i] += h;
            }
        }
    }

    /// Adds the Hessian of the dynamics part of stage `k < N`'s Lagrangian to `block`
    /// (indexed by stage input), by `Dual2Packed<K, T>` over only its Hessian-active inputs (see
    /// [`Structure::dyn_active`]; `K` at least their number): the others enter the RK4 step
    /// and the lateral acceleration linearly, so they are seeded as constants. Exact: the
    /// second derivatives in the active inputs do not depend on whether the others are
    /// held fixed, and every other entry is structurally zero.
    fn add_dynamics_curvature<const K: usize, const T: usize>(
        &self,
        w: &[f64],
        k: usize,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) {
        let pos = &self.structure.dyn_pos;
        let (z, u) = self.seed(w, k, |v, j| Dual2Packed::<K, T>::variable(v, pos[j]));
        let lag = self.dynamics_lagrangian(&z, &u, k, lambda);
        let active = &self.structure.dyn_active;
        for (a, &i) in active.iter().enumerate() {
            for (b, &j) in active.iter().enumerate() {
                block[i][j] += lag.hessian(a, b);
            }
        }
    }

    /// [`Self::add_dynamics_curvature`] for more than 8 active inputs: `Dual2<NS>` over all.
    fn add_dynamics_curvature_full(
        &self,
        w: &[f64],
        k: usize,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) {
        let (z, u) = self.seed(w, k, Dual2::<NS>::variable);
        let lag = self.dynamics_lagrangian(&z, &u, k, lambda);
        add_full(block, &lag);
    }

    /// Adds `sigma` times the Hessians of the control elements `(u_{k-1}, u_k)` (jerk,
    /// steering, acceleration; `Dual2Packed<4, 10>`) to the Hessian values.
    fn add_control_curvature(&self, w: &[f64], sigma: f64, values: &mut [f64]) {
        type D = Dual2Packed<4, 10>;
        for k in 0..self.layout.horizon() {
            let u = self.control(w, k);
            let cur = [D::variable(u[0], 2), D::variable(u[1], 3)];
            let prev = self
                .prev_control(w, k)
                .map(|p| [D::variable(p[0], 0), D::variable(p[1], 1)]);
            let lag = self.control_objective(k, prev, cur) * sigma;
            let s = &self.structure;
            for e in &s.ctrl_scatter[s.ctrl_start[k]..s.ctrl_start[k + 1]] {
                values[e.idx] += lag.hessian(e.i, e.j);
            }
        }
    }

    /// The Hessian of the Lagrangian at `w` into `values` (zeroed first), in the pattern's
    /// order: per block `k = 0..=N` the stage Lagrangian's Hessian over the stage inputs
    /// ([`Self::stage_block`]), scattered; then the control elements.
    pub(super) fn fill_hessian(
        &mut self,
        w: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) {
        values.fill(0.0);
        let mut stack = std::mem::take(&mut self.scratch.stack_dual2);
        for k in 0..=self.layout.horizon() {
            let mut block = [[0.0; NS]; NS];
            self.stage_block(w, k, sigma, lambda, &mut stack, &mut block);
            let s = &self.structure;
            for e in &s.block_scatter[s.block_start[k]..s.block_start[k + 1]] {
                values[e.idx] += block[e.i][e.j];
            }
        }
        self.scratch.stack_dual2 = stack;
        self.add_control_curvature(w, sigma, values);
    }

    /// Adds the Hessian of stage `k`'s Lagrangian to `block`, part by part: the dynamics
    /// (`k < N`), the speed part by the lateral offset where the model allows it, the
    /// remaining state-cost parts, the user constraints (`k >= 1`).
    fn stage_block(
        &self,
        w: &[f64],
        k: usize,
        sigma: f64,
        lambda: &[f64],
        stack: &mut Vec<Dual2<NS>>,
        block: &mut [[f64; NS]; NS],
    ) {
        if k < self.layout.horizon() {
            self.add_dynamics_block(w, k, lambda, block);
        }
        if k >= 1 {
            let by_offset = self.add_speed_block_by_offset(w, k, sigma, lambda, block);
            for which in 0..2 {
                if which == 1 && by_offset {
                    continue;
                }
                self.add_cost_block(w, k, which, sigma, lambda, block);
            }
            if !self.user_programs(k).is_empty() {
                // Functions of z_k only (the control, if any, is seeded but unused).
                let (z, _) = self.seed(w, k, Dual2::<NS>::variable);
                let lag = self.user_lagrangian(&z, k, lambda, stack);
                add_full(block, &lag);
            }
        }
    }

    /// [`Self::add_dynamics_curvature`] monomorphised for the number of active inputs: 4 for
    /// the kinematic bicycle (psi, v, a, delta), 6 for the dynamic one (x, y enter linearly).
    fn add_dynamics_block(&self, w: &[f64], k: usize, lambda: &[f64], block: &mut [[f64; NS]; NS]) {
        match self.structure.dyn_active.len() {
            0 => {}
            1..=3 => self.add_dynamics_curvature::<3, 6>(w, k, lambda, block),
            4 => self.add_dynamics_curvature::<4, 10>(w, k, lambda, block),
            5 => self.add_dynamics_curvature::<5, 15>(w, k, lambda, block),
            6 => self.add_dynamics_curvature::<6, 21>(w, k, lambda, block),
            7 => self.add_dynamics_curvature::<7, 28>(w, k, lambda, block),
            8 => self.add_dynamics_curvature::<8, 36>(w, k, lambda, block),
            _ => self.add_dynamics_curvature_full(w, k, lambda, block),
        }
    }

    /// The speed part by the lateral offset ([`Self::add_speed_curvature_by_offset`]) where
    /// the model allows it with at most 5 other active inputs (4 inputs for both bicycles
    /// instead of 5); returns whether it was added.
    fn add_speed_block_by_offset(
        &self,
        w: &[f64],
        k: usize,
        sigma: f64,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) -> bool {
        let Some(r) = &self.structure.offset else {
            return false;
        };
        let l = lambda;
        match r.active.len() {
            0 => self.add_speed_curvature_by_offset::<1, 1>(r, w, k, sigma, l, block),
            1 => self.add_speed_curvature_by_offset::<2, 3>(r, w, k, sigma, l, block),
            2 => self.add_speed_curvature_by_offset::<3, 6>(r, w, k, sigma, l, block),
            3 => self.add_speed_curvature_by_offset::<4, 10>(r, w, k, sigma, l, block),
            4 => self.add_speed_curvature_by_offset::<5, 15>(r, w, k, sigma, l, block),
            5 => self.add_speed_curvature_by_offset::<6, 21>(r, w, k, sigma, l, block),
            _ => return false,
        }
        true
    }

    /// [`Self::add_cost_curvature`] of part `which` monomorphised for the number of active
    /// inputs; `Dual2<NS>` over all stage inputs beyond 6.
    fn add_cost_block(
        &self,
        w: &[f64],
        k: usize,
        which: usize,
        sigma: f64,
        lambda: &[f64],
        block: &mut [[f64; NS]; NS],
    ) {
        match self.structure.cost_active[which].len() {
            0 => {}
            1..=2 => self.add_cost_curvature::<2, 3>(w, k, which, sigma, lambda, block),
            3 => self.add_cost_curvature::<3, 6>(w, k, which, sigma, lambda, block),
            4 => self.add_cost_curvature::<4, 10>(w, k, which, sigma, lambda, block),
            5 => self.add_cost_curvature::<5, 15>(w, k, which, sigma, lambda, block),
            6 => self.add_cost_curvature::<6, 21>(w, k, which, sigma, lambda, block),
            _ => {
                let (z, u) = self.seed(w, k, Dual2::<NS>::variable);
                let lag = if which == 0 {
                    self.accuracy_lagrangian(&z, k, sigma)
                } else {
                    self.speed_lagrangian(&z, &u, k, sigma, lambda)
                };
                add_full(block, &lag);
            }
        }
    }
}

/// Adds the full Hessian of `lag` to `block`.
fn add_full<const NS: usize>(block: &mut [[f64; NS]; NS], lag: &Dual2<NS>) {
    for (row, h) in block.iter_mut().zip(&lag.hess) {
        for (b, &x) in row.iter_mut().zip(h) {
            *b += x;
        }
    }
}

#[cfg(test)]
mod tests {
    //! The Hessian with the dynamics part over its active inputs only against the previous
    //! evaluation (one `Dual2` over all stage inputs of the whole stage Lagrangian) on random
    //! points, entry by entry.

    use super::super::test_support::{data, dynamic, limits, Rng};
    use super::*;
    use crate::ad::Dual2;
    use crate::data::SpeedTerm;
    use crate::Nlp;
    use corridor_api::State;
    use corridor_models::{KinematicBicycle, Limits, Scalar, VehicleModel, NU};

    impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
        /// The Hessian of the Lagrangian by the previous path: each stage's whole Lagrangian
        /// evaluated on `Dual2<NS>` over all its inputs, each control element on `Dual2<4>`.
        fn hessian_values_dual2(&self, w: &[f64], sigma: f64, lambda: &[f64], values: &mut [f64]) {
            values.fill(0.0);
            let mut stack = Vec::new();
            let horizon = self.layout.horizon();
            for k in 0..=horizon {
                let (z, u) = self.seed(w, k, |v, j| {
                    if k < horizon || j < M::NX {
                        Dual2::<NS>::variable(v, j)
                    } else {
                        Dual2::constant(v)
                    }
                });
                let mut lag = Dual2::<NS>::constant(0.0);
                if k < horizon {
                    lag = lag + self.dynamics_lagrangian(&z, &u, k, lambda);
                }
                if k >= 1 {
                    let (acc, rest) = self.cost_lagrangian(&z, &u, k, sigma, lambda);
                    lag = lag + acc + rest + self.user_lagrangian(&z, k, lambda, &mut stack);
                }
                let s = &self.structure;
                for e in &s.block_scatter[s.block_start[k]..s.block_start[k + 1]] {
                    values[e.idx] += lag.hess[e.i][e.j];
                }
            }
            for k in 0..horizon {
                let u = self.control(w, k);
                let cur = [Dual2::<4>::variable(u[0], 2), Dual2::variable(u[1], 3)];
                let prev = self
                    .prev_control(w, k)
                    .map(|p| [Dual2::<4>::variable(p[0], 0), Dual2::variable(p[1], 1)]);
                let lag = self.control_objective(k, prev, cur) * sigma;
                let s = &self.structure;
                for e in &s.ctrl_scatter[s.ctrl_start[k]..s.ctrl_start[k + 1]] {
                    values[e.idx] += lag.hess[e.i][e.j];
                }
            }
        }
    }

    /// Compares both paths at random points and multipliers; returns the largest mixed
    /// error `|a - b| / max(1, |a|, |b|)` and the largest entry. With `direct`, the speed
    /// part goes over the position inputs even where the model allows the lateral-offset
    /// reduction; without, as the construction chose.
    fn compare<M: VehicleModel, const NS: usize>(model: M, direct: bool) -> (f64, f64) {
        let mut rng = Rng(7);
        let (mut worst, mut largest): (f64, f64) = (0.0, 0.0);
        for speed_term in [
            SpeedTerm::Paper,
            SpeedTerm::VelocityVector,
            SpeedTerm::Directional,
        ] {
            for soft in [false, true] {
                let data = data(speed_term, soft, 12);
                let mut nlp = MpcTranscription::<M, NS>::new(model.clone(), &data).unwrap();
                if direct {
                    nlp.structure.offset = None;
                }
                assert!(!nlp.layout().all_model_rows().is_empty());
                let mut w = nlp.initial_guess().to_vec();
                let m = nlp.num_constraints();
                let nnz = nlp.hessian_pattern().nnz();
                let (mut fast, mut reference) = (vec![0.0; nnz], vec![0.0; nnz]);
                for _ in 0..4 {
                    for (i, x) in w.iter_mut().enumerate() {
                        // States and controls near the guess, speeds well above zero.
                        *x += rng.uniform(-0.3, 0.3) * if i % 7 == 3 { 5.0 } else { 1.0 };
                    }
                    let lambda: Vec<f64> = (0..m).map(|_| rng.uniform(-2.0, 2.0)).collect();
                    let sigma = rng.uniform(0.1, 2.0);
                    nlp.hessian_values(&w, sigma, &lambda, &mut fast).unwrap();
                    nlp.hessian_values_dual2(&w, sigma, &lambda, &mut reference);
                    for (a, b) in fast.iter().zip(&reference) {
                        worst = worst.max((a - b).abs() / 1f64.max(a.abs()).max(b.abs()));
                        largest = largest.max(b.abs());
                    }
                }
            }
        }
        (worst, largest)
    }

    /// How [`Breaking`] breaks the offset reduction's conditions.
    #[derive(Clone, Copy, Debug)]
    enum Break {
        /// A cross wind growing with `x`: the velocity depends on the position.
        Wind,
        /// The API `x` is `x + 0.001 y²`: the position is not affine.
        CurvedPosition,
    }

    /// The kinematic bicycle with one of the offset reduction's conditions broken.
    #[derive(Clone, Debug)]
    struct Breaking {
        car: KinematicBicycle,
        breaks: Break,
    }

    impl VehicleModel for Breaking {
        const NX: usize = 4;
        const STATE_NAMES: &'static [&'static str] = KinematicBicycle::STATE_NAMES;
        type Vector<S: Scalar> = [S; 4];
        fn vector<S: Scalar>(f: impl FnMut(usize) -> S) -> [S; 4] {
            std::array::from_fn(f)
        }
        fn dynamics<S: Scalar>(&self, z: &[S; 4], u: &[S; NU]) -> [S; 4] {
            let mut f = self.car.dynamics(z, u);
            if let Break::Wind = self.breaks {
                f[1] = f[1] + (z[0] * 0.01).sin() * 0.5;
            }
            f
        }
        fn state_bounds(&self) -> ([f64; 4], [f64; 4]) {
            self.car.state_bounds()
        }
        fn limits(&self) -> &Limits {
            self.car.limits()
        }
        fn model_state(&self, state: &State) -> [f64; 4] {
            self.car.model_state(state)
        }
        fn api_array<S: Scalar>(&self, z: &[S; 4]) -> [S; 4] {
            match self.breaks {
                Break::Wind => *z,
                Break::CurvedPosition => [z[0] + z[1] * z[1] * 1e-3, z[1], z[2], z[3]],
            }
        }
    }

    #[test]
    fn without_the_offset_conditions_the_speed_part_goes_over_the_position() {
        for breaks in [Break::Wind, Break::CurvedPosition] {
            let model = Breaking {
                car: KinematicBicycle::new(2.67, 2.10, limits()).unwrap(),
                breaks,
            };
            let d = data(SpeedTerm::Directional, true, 4);
            let s = MpcTranscription::<_, 6>::new(model.clone(), &d)
                .unwrap()
                .structure;
            assert!(s.offset.is_none(), "offset reduction for {breaks:?}");
            let (worst, largest) = compare::<_, 6>(model, false);
            assert!(largest > 1.0, "nothing compared ({largest})");
            assert!(
                worst <= 1e-12,
                "{breaks:?}: largest mixed difference {worst:e}"
            );
        }
    }

    #[test]
    fn reduced_hessian_equals_the_full_stage_dual2_for_the_kinematic_bicycle() {
        // By the lateral offset (as built: the curvature-inputs test checks it is in use)
        // and over the position inputs.
        for direct in [false, true] {
            let model = KinematicBicycle::new(2.67, 2.10, limits()).unwrap();
            let (worst, largest) = compare::<_, 6>(model, direct);
            assert!(largest > 1.0, "nothing compared ({largest})");
            assert!(
                worst <= 1e-12,
                "direct {direct}: largest mixed difference {worst:e}"
            );
        }
    }

    #[test]
    fn reduced_hessian_equals_the_full_stage_dual2_for_the_dynamic_bicycle() {
        for direct in [false, true] {
            let (worst, largest) = compare::<_, 8>(dynamic(), direct);
            assert!(largest > 1.0, "nothing compared ({largest})");
            assert!(
                worst <= 1e-12,
                "direct {direct}: largest mixed difference {worst:e}"
            );
        }
    }
}
