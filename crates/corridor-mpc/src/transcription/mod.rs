//! The multiple-shooting transcription of the MPC problem into an [`Nlp`](crate::Nlp) with exact sparse
//! derivatives by automatic differentiation.
//!
//! One job per module: [`cost`] the cost terms, [`structure`] the sparsity patterns and the
//! maps from element derivatives to pattern positions, [`user`] the compiled user
//! constraints, [`guess`] the starting point and warm start, [`jacobian`] and [`hessian`] the
//! derivative values, [`nlp_impl`] the [`Nlp`](crate::Nlp) implementation, [`violation`] the diagnostics
//! of a point. This module holds the transcription itself: its data, construction and
//! per-step update.

mod cost;
mod guess;
mod hessian;
mod jacobian;
mod nlp_impl;
mod structure;
#[cfg(test)]
mod test_support;
mod user;
mod violation;

pub use cost::{CostTerms, DIRECTIONAL_EPSILON_MPS};
pub use violation::{Violation, ViolationAt};

use crate::ad::{Dual, Dual2};
use crate::data::{
    CorridorConstraint, CorridorFootprint, CostWeights, DataError, ProblemData, SpeedTerm, StepData,
};
use crate::grid::{fill_stage_weights, StageWeights};
use crate::layout::Layout;
use crate::EvalError;
use corridor_api::HalfPlane;
use corridor_models::{Scalar, VehicleModel, NU};
use guess::{fill_guess, initial_model_state, validate_model_state};
use structure::{build_structure, rebuild_user_structure, Structure};
use user::{compile_user, UserSet};

/// What [`MpcTranscription::update`] had to rebuild.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rebuilt {
    /// Same shape: only numbers were refilled; patterns and value maps are untouched.
    NumbersOnly,
    /// The number or sparsity of the user constraints changed: the user rows of the
    /// Jacobian pattern and the user-only entries at the end of the Hessian pattern were
    /// rebuilt, with the per-step Hessian scatter maps. The dynamics and corridor parts
    /// of both patterns were kept.
    UserConstraints,
    /// The horizon changed: everything was rebuilt.
    Everything,
}

/// Numbers of one horizon step `k = 1..=N`.
#[derive(Clone, Copy, Debug)]
struct StepNumbers {
    center: [f64; 2],
    heading_cs: [f64; 2],
    /// Left normal of the corridor heading `psi_c` (not of the desired direction).
    normal: [f64; 2],
    /// Centre-line curvature at the sample, 1/m.
    curvature: f64,
    /// The directional speed term's margin, m/s.
    margin: f64,
    /// The directional speed term's progress-deficit weight (dimensionless).
    deficit_weight: f64,
    /// The running-term time weight of this step, `dt_{k-1} / dt_0` (1 on a uniform grid; see
    /// [`StageWeights`]).
    time_weight: f64,
    /// The half-plane of each corridor row (`0..2P`, [`Layout::corridor_rows`] order): the
    /// step's left and right boundaries, at the body's stations when the step has them
    /// ([`StepData::body_corridor`]).
    row_planes: [HalfPlane; 4],
    v_des: f64,
}

/// Reusable evaluation scratch space (sized at construction; no allocation per call).
#[derive(Clone, Debug, Default)]
struct Scratch<const NS: usize> {
    stack_f64: Vec<f64>,
    stack_dual: Vec<Dual<NS>>,
    stack_dual2: Vec<Dual2<NS>>,
    g: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// The multiple-shooting transcription of one MPC problem for vehicle model `M`, as an
/// [`Nlp`](crate::Nlp) with exact first and second derivatives.
///
/// `NS` is the number of stage inputs `nx + nu` of the model (6 for the kinematic
/// bicycle, the default); a mismatch is a compile-time error. See [`Layout`] for where
/// variables and rows sit, [`ProblemData`] for the data, and the crate docs for an example.
///
/// Derivatives come from evaluating the model's dynamics (through [`rk4_step`](corridor_models::rk4_step)), the cost
/// terms and the user expressions on the dual numbers of [`crate::ad`]: gradient and
/// Jacobian on [`Dual`], the Hessian of the Lagrangian on second-order duals, one stage at a
/// time (`sigma` times the stage's cost plus the multipliers times the stage's constraints,
/// differentiated twice). The stage Lagrangian is differentiated in parts — the dynamics
/// (RK4 step and lateral acceleration), the accuracy term, the speed term with the corridor
/// rows, the user constraints — each over only the stage inputs it has curvature in (known
/// from [`Trace`](crate::ad::Trace); e.g. `psi, v, a, delta` for the kinematic bicycle's RK4 step), with the
/// others held as constants: exact, as those enter the part linearly. The speed term reads
/// the position only through the lateral offset from the centre line; where the model's API
/// position is affine and nothing else in the term depends on it (checked on [`Trace`](crate::ad::Trace)), that
/// part goes over the offset as one input instead of `x` and `y` (4 inputs instead of 5 for
/// both bicycles) and the position's entries follow by the chain rule. Sparsity patterns come
/// from one evaluation on [`Trace`](crate::ad::Trace) per problem shape.
///
/// # Model-owned constraints
///
/// When the model's [`Limits`](corridor_models::Limits) have them, two kinds of rows follow
/// every other row (see [`Layout::with_model_rows`]):
///
/// - lateral acceleration within `±a_max` at both ends of every interval in which a control
///   is held, `k = 0..N-1`: `a_lat(z_k, u_k)` and `a_lat(F(z_k, u_k), u_k)` (`F` the RK4
///   step over the stage's interval `dt_k`, i.e. `z_{k+1}` before `u_{k+1}` takes over), with `a_lat` the model's own
///   [`VehicleModel::lateral_accel`](corridor_models::VehicleModel::lateral_accel). It needs
///   a control, so there is no row "at" `z_N` alone; `k = 0` limits the control about to be
///   applied from the measured state. The end row matters for a model with lateral
///   dynamics: while the control is held, `v_y` and `r` still evolve and the dynamic
///   bicycle's `a_lat` keeps rising (the truck overshot a start-only constraint by 6 % in
///   closed loop). Both are functions of the stage inputs `(z_k, u_k)`, so they have exact
///   first and second derivatives from the same AD and their curvature joins the stage's
///   Lagrangian block;
/// - steering rate, `|delta_k - delta_{k-1}| <= rate dt_k` for `k = 1..N-1`, and
///   `|delta_0 - delta_prev| <= rate dt_0` when [`ProblemData::previous_control`] is given
///   (without it that row is present but unbounded, so the structure does not depend on it).
///   Linear.
///
/// A model without the limits gets no rows: the paper's problem is unchanged.
///
/// # Time grid
///
/// Stage `k` lasts its own interval `dt_k` ([`ProblemData::grid`](crate::ProblemData)): its RK4
/// step, its steering-rate row and its lateral-acceleration end row use it, and its cost
/// terms carry the time weights of [`StageWeights`] (exactly 1 on a uniform grid, whose
/// numbers are therefore those of the unweighted sums).
#[derive(Clone, Debug)]
pub struct MpcTranscription<M: VehicleModel, const NS: usize = 6> {
    model: M,
    layout: Layout,
    /// `dt_k`, s, per stage `k = 0..N-1`.
    intervals: Vec<f64>,
    /// The cost's time weights per stage.
    stage_weights: Vec<StageWeights>,
    /// `t_0..t_N`, s.
    times: Vec<f64>,
    z_init: Vec<f64>,
    previous: Option<[f64; NU]>,
    weights: CostWeights,
    speed_term: SpeedTerm,
    /// Soft-corridor penalty `rho` per metre of slack (0: hard corridor, no slacks).
    penalty: f64,
    /// The footprint the corridor rows keep inside.
    footprint: CorridorFootprint,
    /// Per corridor row of a step: the body-frame point it keeps inside
    /// ([`CorridorFootprint::row_points`]; the first `2 P` entries are used).
    row_points: [[f64; 2]; 4],
    steps: Vec<StepNumbers>,
    user: UserSet<NS>,
    user_spare: UserSet<NS>,
    guess: Vec<f64>,
    guess_spare: Vec<f64>,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
    structure: Structure,
    scratch: Scratch<NS>,
}

/// The transcription for the paper's kinematic bicycle (6 stage inputs). In expression
/// position the default `NS` is not inferred, so this alias saves writing it.
pub type KinematicTranscription = MpcTranscription<corridor_models::KinematicBicycle, 6>;

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    const DIMENSIONS_MATCH: () = assert!(
        M::NX + NU == NS && NS <= 64,
        "NS must equal the model's nx + nu (and be at most 64)"
    );

    /// Transcribes the problem `data` for `model`.
    ///
    /// # Errors
    /// [`DataError`] naming the step and value of the first unusable datum (see
    /// [`ProblemData::validate_numbers`]; constraint expressions are compiled and must
    /// evaluate to a finite value at the initial guess).
    pub fn new(model: M, data: &ProblemData) -> Result<Self, DataError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::DIMENSIONS_MATCH;
        let horizon = data.horizon();
        let counts: Vec<usize> = data.steps.iter().map(|s| s.constraints.len()).collect();
        let layout = layout_of(&model, horizon, &counts)
            .with_corridor_slacks(data.corridor.is_soft())
            .with_corridor_points_per_side(data.footprint.points_per_side());
        data.validate_numbers(model.limits(), layout.num_variables())?;
        validate_model_state::<M>(data)?;
        let mut guess = vec![0.0; layout.num_variables()];
        fill_guess(&model, &layout, data, &mut guess);
        let mut user = UserSet::default();
        compile_user(&model, &layout, data, &guess, &mut user)?;
        let (x_lower, x_upper) = variable_bounds(&model, &layout);
        let structure = build_structure(&model, &layout, data.grid.control_period(), &user);
        let n = layout.num_variables();
        let m = layout.num_constraints();
        let mut out = Self {
            model,
            layout,
            intervals: Vec::with_capacity(horizon),
            stage_weights: Vec::with_capacity(horizon),
            times: Vec::with_capacity(horizon + 1),
            z_init: Vec::new(),
            previous: None,
            weights: data.weights,
            speed_term: data.speed_term,
            penalty: data.corridor.penalty(),
            footprint: data.footprint,
            row_points: row_points(&data.footprint),
            steps: Vec::with_capacity(horizon),
            user,
            user_spare: UserSet::default(),
            guess,
            guess_spare: vec![0.0; n],
            x_lower,
            x_upper,
            structure,
            scratch: Scratch {
                g: vec![0.0; m],
                lower: vec![0.0; m],
                upper: vec![0.0; m],
                ..Scratch::default()
            },
        };
        out.refill_numbers(data);
        out.reserve_stacks();
        Ok(out)
    }

    /// Loads the data of a new MPC step. When the shape is unchanged (same horizon, same
    /// number and sparsity of user constraints per step) only numbers are refilled; else
    /// only what must change is rebuilt (see [`Rebuilt`]). On error nothing is changed.
    ///
    /// # Errors
    /// As [`MpcTranscription::new`].
    pub fn update(&mut self, data: &ProblemData) -> Result<Rebuilt, DataError> {
        if data.horizon() != self.layout.horizon()
            || data.corridor.is_soft() != self.layout.has_corridor_slacks()
            || data.footprint.points_per_side() != self.layout.corridor_points_per_side()
        {
            *self = Self::new(self.model.clone(), data)?;
            return Ok(Rebuilt::Everything);
        }
        data.validate_numbers(self.model.limits(), self.layout.num_variables())?;
        validate_model_state::<M>(data)?;
        let counts_match = data
            .steps
            .iter()
            .map(|s| s.constraints.len())
            .eq(self.layout.user_counts());
        // The guess and the compiled constraints are prepared in spare buffers first, so
        // that an error leaves the transcription as it was.
        let mut guess = std::mem::take(&mut self.guess_spare);
        guess.resize(self.layout.num_variables(), 0.0);
        fill_guess(&self.model, &self.layout, data, &mut guess);
        let mut user = std::mem::take(&mut self.user_spare);
        let layout_for_compile = if counts_match {
            None
        } else {
            let counts: Vec<usize> = data.steps.iter().map(|s| s.constraints.len()).collect();
            Some(
                layout_of(&self.model, data.horizon(), &counts)
                    .with_corridor_slacks(self.layout.has_corridor_slacks())
                    .with_corridor_points_per_side(self.layout.corridor_points_per_side()),
            )
        };
        let compiled = compile_user(
            &self.model,
            layout_for_compile.as_ref().unwrap_or(&self.layout),
            data,
            &guess,
            &mut user,
        );
        if let Err(e) = compiled {
            self.guess_spare = guess;
            self.user_spare = user;
            return Err(e);
        }
        self.guess_spare = std::mem::replace(&mut self.guess, guess);
        let same = user.same_structure(&self.user);
        self.user_spare = std::mem::replace(&mut self.user, user);
        self.weights = data.weights;
        self.speed_term = data.speed_term;
        self.penalty = data.corridor.penalty();
        self.footprint = data.footprint;
        self.row_points = row_points(&data.footprint);
        self.refill_numbers(data);
        self.reserve_stacks();
        if same {
            // The dynamics Jacobian and Hessian structure does not depend on the intervals
            // (constants in the RK4 step), so nothing structural changes.
            return Ok(Rebuilt::NumbersOnly);
        }
        if let Some(layout) = layout_for_compile {
            self.layout = layout;
            let m = self.layout.num_constraints();
            self.scratch.g.resize(m, 0.0);
            self.scratch.lower.resize(m, 0.0);
            self.scratch.upper.resize(m, 0.0);
        }
        rebuild_user_structure(&self.layout, &self.user, &mut self.structure);
        Ok(Rebuilt::UserConstraints)
    }

    fn refill_numbers(&mut self, data: &ProblemData) {
        self.z_init.clear();
        let z_init = initial_model_state(&self.model, data);
        self.z_init.extend_from_slice(z_init.as_ref());
        self.previous = data.previous_control.map(|u| u.to_array());
        data.grid
            .fill_intervals(data.horizon(), &mut self.intervals);
        fill_stage_weights(&self.intervals, &mut self.stage_weights);
        data.grid.fill_times(data.horizon(), &mut self.times);
        let weights = &self.stage_weights;
        self.steps.clear();
        self.steps
            .extend(data.steps.iter().enumerate().map(|(i, s)| {
                let (sin, cos) = s.desired_heading.unwrap_or(s.corridor.heading).sin_cos();
                let (nx, ny) = s.corridor.left_normal();
                StepNumbers {
                    center: [s.corridor.center_x, s.corridor.center_y],
                    heading_cs: [cos, sin],
                    normal: [nx, ny],
                    curvature: s.curvature,
                    margin: data.directional_margin_mps,
                    deficit_weight: data.directional_deficit_weight,
                    time_weight: weights[i].running,
                    row_planes: row_planes(s, &data.footprint),
                    v_des: s.desired_speed,
                }
            }));
    }

    fn reserve_stacks(&mut self) {
        let d = self.user.max_stack;
        let s = &mut self.scratch;
        s.stack_f64.reserve(d.saturating_sub(s.stack_f64.len()));
        s.stack_dual.reserve(d.saturating_sub(s.stack_dual.len()));
        s.stack_dual2.reserve(d.saturating_sub(s.stack_dual2.len()));
    }

    /// The layout: where each variable and row sits.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The vehicle model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The stage intervals `dt_0..dt_{N-1}` in use, s.
    pub fn intervals(&self) -> &[f64] {
        &self.intervals
    }

    /// The cost weights in use.
    pub fn weights(&self) -> &CostWeights {
        &self.weights
    }

    /// The starting point [`Nlp::initial_point`](crate::Nlp::initial_point) returns.
    pub fn initial_guess(&self) -> &[f64] {
        &self.guess
    }

    /// Whether the corridor is soft, and its penalty.
    pub fn corridor(&self) -> CorridorConstraint {
        if self.layout.has_corridor_slacks() {
            CorridorConstraint::Soft {
                penalty: self.penalty,
            }
        } else {
            CorridorConstraint::Hard
        }
    }

    /// The footprint the corridor rows keep inside the corridor.
    pub fn footprint(&self) -> CorridorFootprint {
        self.footprint
    }

    /// Corridor row `r` (`0..2P`, [`Layout::corridor_rows`] order) of step `st` at the API
    /// state `p`: the step's left (`r < P`) or right boundary at the row's body point.
    #[inline(always)]
    fn corridor_row_at<S: Scalar>(&self, p: &[S; 4], st: &StepNumbers, r: usize) -> S {
        cost::body_corridor_row(p, &st.row_planes[r], self.row_points[r])
    }

    /// The model state `z_k` of a point `w` mapped to the API state.
    pub fn state_at(&self, w: &[f64], k: usize) -> Option<corridor_api::State> {
        let r = self.layout.state_range(k);
        let z = w.get(r)?;
        let v = M::vector(|i| z[i]);
        Some(self.model.api_state(&v))
    }

    /// The control `u_k` (`k = 0..N`) of a point `w`.
    pub fn control_at(&self, w: &[f64], k: usize) -> Option<corridor_api::Control> {
        if k >= self.layout.horizon() {
            return None;
        }
        let u = w.get(self.layout.control_range(k))?;
        Some(corridor_api::Control::new(u[0], u[1]))
    }

    fn check_len(&self, what: &'static str, w: &[f64]) -> Result<(), EvalError> {
        let n = self.layout.num_variables();
        if w.len() != n {
            return Err(EvalError::new(
                what,
                format!(
                    "point has {} entries, the problem has {n} variables",
                    w.len()
                ),
            ));
        }
        Ok(())
    }

    #[inline]
    fn api_f64(&self, w: &[f64], k: usize) -> [f64; 4] {
        let s = self.layout.state_index(k);
        let z = M::vector(|i| w[s + i]);
        self.model.api_array(&z)
    }

    /// The reference point's velocity `(xdot, ydot)` at stage `k` from the dynamics, when the
    /// stage has a control (`k < N`) and the speed term uses it.
    #[inline(always)]
    fn stage_velocity<S: Scalar>(&self, k: usize, z: &M::Vector<S>, u: &[S; NU]) -> Option<[S; 2]> {
        if k >= self.layout.horizon() || self.speed_term == SpeedTerm::Paper {
            return None;
        }
        let f = self.model.dynamics(z, u);
        let d = self.model.api_array(&f);
        Some([d[0], d[1]])
    }

    fn velocity_f64(&self, w: &[f64], k: usize) -> Option<[f64; 2]> {
        if k >= self.layout.horizon() {
            return None;
        }
        let s = self.layout.state_index(k);
        let z = M::vector(|i| w[s + i]);
        self.stage_velocity(k, &z, &self.control(w, k))
    }

    #[inline]
    fn control(&self, w: &[f64], k: usize) -> [f64; NU] {
        let s = self.layout.control_index(k);
        [w[s], w[s + 1]]
    }

    #[inline]
    fn prev_control(&self, w: &[f64], k: usize) -> Option<[f64; NU]> {
        if k == 0 {
            self.previous
        } else {
            Some(self.control(w, k - 1))
        }
    }

    /// The steering angle `u_k` is rate-limited against: `delta_{k-1}`, or for `k = 0` the
    /// previously applied one (0 without one; that row is then unbounded).
    #[inline]
    fn prev_steer(&self, w: &[f64], k: usize) -> f64 {
        self.prev_control(w, k).map_or(0.0, |p| p[1])
    }

    /// Stage inputs `(z_k, u_k)` (or `z_N` alone) seeded as the `NS` AD inputs.
    #[inline]
    fn seed<S: Scalar>(
        &self,
        w: &[f64],
        k: usize,
        var: impl Fn(f64, usize) -> S,
    ) -> (M::Vector<S>, [S; NU]) {
        let s = self.layout.state_index(k);
        let z = M::vector(|i| var(w[s + i], i));
        let u = if k < self.layout.horizon() {
            [var(w[s + M::NX], M::NX), var(w[s + M::NX + 1], M::NX + 1)]
        } else {
            [S::constant(0.0), S::constant(0.0)]
        };
        (z, u)
    }
}

/// [`CorridorFootprint::row_points`] in a fixed array (no allocation per update).
fn row_points(footprint: &CorridorFootprint) -> [[f64; 2]; 4] {
    let mut out = [[0.0; 2]; 4];
    for (o, p) in out.iter_mut().zip(footprint.row_points()) {
        *o = p;
    }
    out
}

/// Each corridor row's half-plane for step `s`, in [`CorridorFootprint::row_points`] order:
/// `[left, right, ..]` for the reference point (the last two unused); `[front-left,
/// rear-left, front-right, rear-right]` for a rectangle, from the body's stations when the
/// step has them, else all from the step's corridor.
fn row_planes(s: &StepData, footprint: &CorridorFootprint) -> [HalfPlane; 4] {
    let [left, right] = s.corridor.boundaries();
    match (footprint, &s.body_corridor) {
        (CorridorFootprint::ReferencePoint, _) => [left, right, right, right],
        (CorridorFootprint::Rectangle { .. }, Some(b)) => {
            let [front_left, front_right] = b.front.boundaries();
            let [rear_left, rear_right] = b.rear.boundaries();
            [front_left, rear_left, front_right, rear_right]
        }
        (CorridorFootprint::Rectangle { .. }, None) => [left, left, right, right],
    }
}

/// The layout for `model`: the model-owned rows exist exactly when the model has the limit.
fn layout_of<M: VehicleModel>(model: &M, horizon: usize, counts: &[usize]) -> Layout {
    let l = model.limits();
    Layout::new(horizon, M::NX, NU, counts).with_model_rows(
        l.lateral_accel_limit().is_some(),
        l.steer_rate_limit().is_some(),
    )
}

fn variable_bounds<M: VehicleModel>(model: &M, layout: &Layout) -> (Vec<f64>, Vec<f64>) {
    let n = layout.num_variables();
    let (mut lo, mut up) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    let (zl, zu) = model.state_bounds();
    let (ul, uu) = model.control_bounds();
    // z_0 is free: it is pinned by equality rows, so no bound depends on the data.
    for k in 1..=layout.horizon() {
        let r = layout.state_range(k);
        lo[r.clone()].copy_from_slice(zl.as_ref());
        up[r].copy_from_slice(zu.as_ref());
    }
    for k in 0..layout.horizon() {
        let r = layout.control_range(k);
        lo[r.clone()].copy_from_slice(&ul);
        up[r].copy_from_slice(&uu);
    }
    // Corridor slacks: s_k >= 0, no upper bound.
    lo[layout.slack_range()].fill(0.0);
    (lo, up)
}
