//! The multiple-shooting transcription of the MPC problem into an [`Nlp`] with exact sparse
//! derivatives by automatic differentiation.

use crate::ad::{Dual, Dual2, Dual2Packed, Trace};
use crate::data::{
    validate_guess, CorridorConstraint, CostWeights, DataError, ProblemData, SpeedTerm,
};
use crate::layout::{Layout, RowKind};
use crate::program;
use crate::{EvalError, Nlp, SparsityPattern};
use corridor_api::{ApiError, ExprError, HalfPlane, PostfixOp};
use corridor_models::{rk4_step, Scalar, VehicleModel, NU};
use std::collections::{BTreeSet, HashMap};
use std::ops::Range;

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// The unweighted value of each of the five cost terms at a point (see [`CostWeights`] for
/// their definitions and units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CostTerms {
    /// `J_accuracy`, m².
    pub accuracy: f64,
    /// `J_speed`, (m/s)².
    pub speed: f64,
    /// `J_jerk`, (m/s²)².
    pub jerk: f64,
    /// `J_steering`, deg².
    pub steering: f64,
    /// `J_accel`, (m/s²)².
    pub accel: f64,
}

impl CostTerms {
    /// `J` for the given weights.
    pub fn weighted(&self, w: &CostWeights) -> f64 {
        w.accuracy * self.accuracy
            + w.speed * self.speed
            + w.jerk * self.jerk
            + w.steering * self.steering
            + w.accel * self.accel
    }
}

/// Where the largest violation of a point was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViolationAt {
    /// A constraint row.
    Row(RowKind),
    /// A variable bound (index in `w`).
    Variable(usize),
}

/// The largest violation of the constraints and variable bounds at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// `max(0, g_L - g, g - g_U, x_L - x, x - x_U)` over all rows and variables, in the
    /// row's or variable's units.
    pub max: f64,
    /// Where it is (`None` when nothing is violated).
    pub at: Option<ViolationAt>,
}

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
    planes: [HalfPlane; 2],
    v_des: f64,
}

/// The compiled user constraints of all steps, in row order.
#[derive(Clone, Debug, Default)]
struct UserSet<const NS: usize> {
    ops: Vec<PostfixOp>,
    programs: Vec<Range<usize>>,
    traces: Vec<Trace<NS>>,
    counts: Vec<usize>,
    max_stack: usize,
}

impl<const NS: usize> UserSet<NS> {
    fn clear(&mut self) {
        self.ops.clear();
        self.programs.clear();
        self.traces.clear();
        self.counts.clear();
        self.max_stack = 0;
    }

    fn same_structure(&self, other: &Self) -> bool {
        self.counts == other.counts && self.traces == other.traces
    }
}

/// One local Hessian entry of an element and where it goes in the values array.
#[derive(Clone, Copy, Debug)]
struct Scatter {
    i: usize,
    j: usize,
    idx: usize,
}

/// Patterns and the maps from element derivatives to pattern positions.
#[derive(Clone, Debug)]
struct Structure {
    /// Per model state `i`: which stage inputs `F_i` depends on.
    dyn_deps: Vec<u64>,
    /// Which model states the corridor rows depend on.
    corridor_dep: u64,
    /// Which stage inputs the model's lateral acceleration at the start and at the end of
    /// the interval depend on (0 without the rows).
    lateral_dep: [u64; 2],

    /// The stage inputs with dynamics curvature (those in a nonzero Hessian entry of the RK4
    /// step or the lateral acceleration), ascending.
    dyn_active: Vec<usize>,
    /// Per stage input: its position in `dyn_active`, or `usize::MAX` (a constant for the
    /// dynamics part's `Dual2`).
    dyn_pos: Vec<usize>,
    /// The stage inputs with curvature in the two state-cost parts (accuracy; speed term
    /// through the velocity and corridor rows; see `cost_lagrangian`), ascending; the
    /// user constraints are not included.
    cost_active: [Vec<usize>; 2],
    /// Per part and stage input: its position in `cost_active`, or `usize::MAX`.
    cost_pos: [Vec<usize>; 2],
    /// The speed part over the lateral offset instead of the position, when the model
    /// allows it (see [`OffsetReduction`]); else it goes over `cost_active[1]`.
    offset: Option<OffsetReduction>,
    /// Lower Hessian pattern of the dynamics (union over outputs), local to a stage.
    dyn_hess: Vec<(usize, usize)>,
    /// Lower Hessian pattern of the state terms (cost, corridor), local to a stage.
    state_hess: Vec<(usize, usize)>,
    /// Lower Hessian pattern of the control element `(u_{k-1}, u_k)`.
    ctrl_hess: Vec<(usize, usize)>,
    jacobian: SparsityPattern,
    jacobian_base_rows: Vec<usize>,
    jacobian_base_cols: Vec<usize>,
    hessian: SparsityPattern,
    hessian_base_rows: Vec<usize>,
    hessian_base_cols: Vec<usize>,
    hessian_base: HashMap<(usize, usize), usize>,
    /// Scatter lists of the blocks `k = 0..=N` (block `N` is `z_N` alone).
    block_scatter: Vec<Scatter>,
    block_start: Vec<usize>,
    /// Scatter lists of the control elements `k = 0..N`.
    ctrl_scatter: Vec<Scatter>,
    ctrl_start: Vec<usize>,
}

/// The speed part of the stage Lagrangian (speed term plus corridor rows) differentiated
/// over the lateral offset `n` ([`lateral_offset`]) and the stage inputs other than the
/// position, instead of over `x` and `y` separately: one input fewer (4 instead of 5 for both
/// bicycles).
///
/// Exact under conditions checked on [`Trace`] at construction: the API position `(p_0,
/// p_1)` is affine in the stage inputs (so `n` is, with the constant gradient
/// `a = J_p^T normal`, and the corridor rows have no curvature at all), and neither the
/// heading, the speed nor the dynamics' velocity depends on the inputs the position does
/// (so the speed term is `J(n(s), q)` with `q` the other inputs). Then, with `H` the
/// Hessian of `J` over `(n, q)`: `d²/ds_i ds_j = a_i a_j H_nn` for position inputs `i, j`,
/// `a_i H_nq` across, and `H_qq` among the others. A model for which the conditions fail
/// keeps the direct path.
#[derive(Clone, Debug)]
struct OffsetReduction {
    /// Per stage input `i`: `(dp_0/ds_i, dp_1/ds_i)`, constant.
    position_grad: Vec<[f64; 2]>,
    /// The stage inputs the position depends on, ascending.
    position_inputs: Vec<usize>,
    /// The other stage inputs with curvature in the speed part, ascending (AD input
    /// `1 + a` for `active[a]`; `n` is AD input 0).
    active: Vec<usize>,
    /// Per stage input: its AD input, or `usize::MAX` (a constant).
    pos: Vec<usize>,
}

impl OffsetReduction {
    /// The reduction, if the traces (over the stage inputs) of the API state `p`, the
    /// dynamics' velocity `vel` and the speed part `speed_part` (all speed terms and the
    /// corridor rows) satisfy its conditions; `grad` are the Jacobian rows of `(p_0, p_1)` at
    /// any point (constant when they are affine).
    fn new<const NS: usize>(
        p: &[Trace<NS>; 4],
        vel: &[Trace<NS>; 2],
        speed_part: &Trace<NS>,
        grad: [[f64; NS]; 2],
    ) -> Option<Self> {
        let affine = |t: &Trace<NS>| t.hess.iter().all(|&h| h == 0);
        if !(affine(&p[0]) && affine(&p[1])) {
            return None;
        }
        let position = p[0].dep | p[1].dep;
        if position & (p[2].dep | p[3].dep | vel[0].dep | vel[1].dep) != 0 {
            return None;
        }
        let active: Vec<usize> = (0..NS)
            .filter(|&i| position & (1 << i) == 0 && speed_part.hess[i] != 0)
            .collect();
        let mut pos = vec![usize::MAX; NS];
        for (a, &i) in active.iter().enumerate() {
            pos[i] = a + 1;
        }
        Some(Self {
            position_grad: (0..NS).map(|i| [grad[0][i], grad[1][i]]).collect(),
            position_inputs: bits(position).collect(),
            active,
            pos,
        })
    }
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
/// [`Nlp`] with exact first and second derivatives.
///
/// `NS` is the number of stage inputs `nx + nu` of the model (6 for the kinematic
/// bicycle, the default); a mismatch is a compile-time error. See [`Layout`] for where
/// variables and rows sit, [`ProblemData`] for the data, and the crate docs for an example.
///
/// Derivatives come from evaluating the model's dynamics (through [`rk4_step`]), the cost
/// terms and the user expressions on the dual numbers of [`crate::ad`]: gradient and
/// Jacobian on [`Dual`], the Hessian of the Lagrangian on second-order duals, one stage at a
/// time (`sigma` times the stage's cost plus the multipliers times the stage's constraints,
/// differentiated twice). The stage Lagrangian is differentiated in parts — the dynamics
/// (RK4 step and lateral acceleration), the accuracy term, the speed term with the corridor
/// rows, the user constraints — each over only the stage inputs it has curvature in (known
/// from [`Trace`]; e.g. `psi, v, a, delta` for the kinematic bicycle's RK4 step), with the
/// others held as constants: exact, as those enter the part linearly. The speed term reads
/// the position only through the lateral offset from the centre line; where the model's API
/// position is affine and nothing else in the term depends on it (checked on [`Trace`]), that
/// part goes over the offset as one input instead of `x` and `y` (4 inputs instead of 5 for
/// both bicycles) and the position's entries follow by the chain rule. Sparsity patterns come
/// from one evaluation on [`Trace`] per problem shape.
///
/// # Model-owned constraints
///
/// When the model's [`Limits`](corridor_models::Limits) have them, two kinds of rows follow
/// every other row (see [`Layout::with_model_rows`]):
///
/// - lateral acceleration within `±a_max` at both ends of every interval in which a control
///   is held, `k = 0..N-1`: `a_lat(z_k, u_k)` and `a_lat(F(z_k, u_k), u_k)` (`F` the RK4
///   step, i.e. `z_{k+1}` before `u_{k+1}` takes over), with `a_lat` the model's own
///   [`VehicleModel::lateral_accel`](corridor_models::VehicleModel::lateral_accel). It needs
///   a control, so there is no row "at" `z_N` alone; `k = 0` limits the control about to be
///   applied from the measured state. The end row matters for a model with lateral
///   dynamics: while the control is held, `v_y` and `r` still evolve and the dynamic
///   bicycle's `a_lat` keeps rising (the truck overshot a start-only constraint by 6 % in
///   closed loop). Both are functions of the stage inputs `(z_k, u_k)`, so they have exact
///   first and second derivatives from the same AD and their curvature joins the stage's
///   Lagrangian block;
/// - steering rate, `|delta_k - delta_{k-1}| <= rate dt` for `k = 1..N-1`, and
///   `|delta_0 - delta_prev| <= rate dt` when [`ProblemData::previous_control`] is given
///   (without it that row is present but unbounded, so the structure does not depend on it).
///   Linear.
///
/// A model without the limits gets no rows: the paper's problem is unchanged.
#[derive(Clone, Debug)]
pub struct MpcTranscription<M: VehicleModel, const NS: usize = 6> {
    model: M,
    layout: Layout,
    dt: f64,
    z_init: Vec<f64>,
    previous: Option<[f64; NU]>,
    weights: CostWeights,
    speed_term: SpeedTerm,
    /// Soft-corridor penalty `rho` per metre of slack (0: hard corridor, no slacks).
    penalty: f64,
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

fn bits(mut mask: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        if mask == 0 {
            None
        } else {
            let j = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            Some(j)
        }
    })
}

fn lower_pairs<const N: usize>(t: &Trace<N>, limit: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..N.min(limit) {
        for j in 0..=i {
            if t.hessian_has(i, j) {
                out.push((i, j));
            }
        }
    }
    out
}

/// The smoothing speed `eps` of [`SpeedTerm::Directional`], m/s: at `v = v_des` a heading
/// error `theta` costs about `eps v theta²` (instead of `v² theta²` for
/// [`SpeedTerm::VelocityVector`]).
pub const DIRECTIONAL_EPSILON_MPS: f64 = 0.1;

/// The state cost terms `(J_accuracy, J_speed)` of one step, unweighted (see
/// [`speed_cost`] for `vel`).
#[inline(always)]
fn state_cost<S: Scalar>(
    p: &[S; 4],
    vel: Option<[S; 2]>,
    st: &StepNumbers,
    speed: SpeedTerm,
) -> (S, S) {
    (accuracy_cost(p, st), speed_cost(p, vel, st, speed))
}

/// `J_accuracy` of one step, unweighted, m²: the squared distance of the API position
/// `(p[0], p[1])` from the centre-line sample.
#[inline(always)]
fn accuracy_cost<S: Scalar>(p: &[S; 4], st: &StepNumbers) -> S {
    let dx = p[0] - st.center[0];
    let dy = p[1] - st.center[1];
    dx * dx + dy * dy
}

/// `J_speed` of one step, unweighted, (m/s)².
///
/// `vel` is the velocity `(xdot, ydot)` of the reference point from the model's dynamics at
/// `(z_k, u_k)` (m/s) where the stage has a control (`k < N`); without it (`k = N`) the
/// velocity is taken along the yaw, `v (cos psi, sin psi)`.
#[inline(always)]
fn speed_cost<S: Scalar>(p: &[S; 4], vel: Option<[S; 2]>, st: &StepNumbers, speed: SpeedTerm) -> S {
    speed_cost_at(lateral_offset(p, st), p, vel, st, speed)
}

/// The signed lateral offset `n` (m, positive to the left) of the API position `(p[0], p[1])`
/// from the centre-line sample, along the corridor's left normal.
#[inline(always)]
fn lateral_offset<S: Scalar>(p: &[S; 4], st: &StepNumbers) -> S {
    (p[0] - st.center[0]) * st.normal[0] + (p[1] - st.center[1]) * st.normal[1]
}

/// [`speed_cost`] with the lateral offset `n` ([`lateral_offset`]) given: the position
/// `(p[0], p[1])` enters the speed term only through `n` (and is not read here), so the
/// Hessian can take `n` as one input instead of `x` and `y` (see
/// [`OffsetReduction`]).
#[inline(always)]
fn speed_cost_at<S: Scalar>(
    n: S,
    p: &[S; 4],
    vel: Option<[S; 2]>,
    st: &StepNumbers,
    speed: SpeedTerm,
) -> S {
    match speed {
        SpeedTerm::Paper => {
            let dv = p[3] - st.v_des;
            dv * dv
        }
        SpeedTerm::VelocityVector => {
            let [vx, vy] = vel.unwrap_or_else(|| {
                let (s, c) = p[2].sin_cos();
                [p[3] * c, p[3] * s]
            });
            let ex = vx - st.v_des * st.heading_cs[0];
            let ey = vy - st.v_des * st.heading_cs[1];
            ex * ex + ey * ey
        }
        SpeedTerm::Directional => {
            // e = v - v_des; D = v (1 - cos(psi - psi_d)) >= 0 is the progress lost to the
            // heading error. J = e² + D² + 2 sqrt(e² + eps²) D >= max(e², (e - D)²): neither
            // keeping |v| while progressing less nor turning instead of braking can beat
            // driving straight; smooth everywhere.
            //
            // Speeds are measured as rates of progress along the centre line: at a lateral
            // offset `n` from a centre line of curvature `kappa` a speed `v` along the road
            // moves the centre-line point at `v / (1 - kappa n)`; `g = exp(kappa n)` is that
            // factor to first order, smooth and never singular, and `(1 - kappa n) g <= 1`
            // makes any offset (inside or outside of a bend) at a given centre-line progress
            // cost a little more speed term than the centre, never less. Without it a car
            // behind a slower one on a bend keeps more speed on the outside edge (same
            // centre-line progress, smaller deficit) and runs there.
            let g = (n * st.curvature).exp();
            let e = p[3] * g - st.v_des;
            let [vx, vy] = vel.unwrap_or_else(|| {
                let (s, c) = p[2].sin_cos();
                [p[3] * c, p[3] * s]
            });
            let loss = (p[3] - (vx * st.heading_cs[0] + vy * st.heading_cs[1])) * g;
            let eps2 = DIRECTIONAL_EPSILON_MPS * DIRECTIONAL_EPSILON_MPS;
            // The progress deficit `q = max(0, v_des - progress)` (smoothed; progress =
            // `e + v_des - D`): behind a slower car the first three terms are flat along
            // "same progress, more speed spent sideways" (`e² + D² + 2|e|D = P²` for
            // `e = D - P`), so weaving at the desired speed costs no more than braking to the
            // lead's; `2 w q D` makes it cost `2 w P D` more. Near `v = v_des` on a free road
            // `q ~ D`, so a lane change's heading error pays only `~ 2 w D²`.
            let deficit = loss - e;
            let q = (deficit + (deficit * deficit + eps2).sqrt()) * 0.5;
            e * e
                + loss * loss
                + ((e * e + eps2).sqrt() + st.margin + q * st.deficit_weight) * loss * 2.0
        }
    }
}

/// The control cost terms `(J_jerk, J_steering, J_accel)` of the element
/// `(u_{k-1}, u_k)`, unweighted; `prev` is `None` for `k = 0` without a previous control.
#[inline(always)]
fn control_cost<S: Scalar>(prev: Option<[S; NU]>, cur: [S; NU]) -> (S, S, S) {
    let accel = cur[0] * cur[0];
    match prev {
        Some(p) => {
            let da = cur[0] - p[0];
            let dd = (cur[1] - p[1]) * DEG_PER_RAD;
            (da * da, dd * dd, accel)
        }
        None => (S::constant(0.0), S::constant(0.0), accel),
    }
}

#[inline]
fn corridor_row<S: Scalar>(p: &[S; 4], h: &HalfPlane) -> S {
    p[0] * h.ax + p[1] * h.ay - h.b
}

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
        let layout =
            layout_of(&model, horizon, &counts).with_corridor_slacks(data.corridor.is_soft());
        data.validate_numbers(model.limits(), layout.num_variables())?;
        validate_model_state::<M>(data)?;
        let mut guess = vec![0.0; layout.num_variables()];
        fill_guess(&model, &layout, data, &mut guess);
        let mut user = UserSet::default();
        compile_user(&model, &layout, data, &guess, &mut user)?;
        let (x_lower, x_upper) = variable_bounds(&model, &layout);
        let structure = build_structure(&model, &layout, data.dt, &user);
        let n = layout.num_variables();
        let m = layout.num_constraints();
        let mut out = Self {
            model,
            layout,
            dt: data.dt,
            z_init: Vec::new(),
            previous: None,
            weights: data.weights,
            speed_term: data.speed_term,
            penalty: data.corridor.penalty(),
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
                    .with_corridor_slacks(self.layout.has_corridor_slacks()),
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
        self.dt = data.dt;
        self.weights = data.weights;
        self.speed_term = data.speed_term;
        self.penalty = data.corridor.penalty();
        self.refill_numbers(data);
        self.reserve_stacks();
        if same {
            // The dynamics Jacobian and Hessian structure does not depend on dt (a
            // constant in the RK4 step), so nothing structural changes.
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
        self.steps.clear();
        self.steps.extend(data.steps.iter().map(|s| {
            let (sin, cos) = s.desired_heading.unwrap_or(s.corridor.heading).sin_cos();
            let (nx, ny) = s.corridor.left_normal();
            StepNumbers {
                center: [s.corridor.center_x, s.corridor.center_y],
                heading_cs: [cos, sin],
                normal: [nx, ny],
                curvature: s.curvature,
                margin: data.directional_margin_mps,
                deficit_weight: data.directional_deficit_weight,
                planes: s.corridor.boundaries(),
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

    /// The cost weights in use.
    pub fn weights(&self) -> &CostWeights {
        &self.weights
    }

    /// The starting point [`Nlp::initial_point`] returns.
    pub fn initial_guess(&self) -> &[f64] {
        &self.guess
    }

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
    /// that large. The shifted guess then satisfies every dynamics row `prev` satisfied.
    /// `prev` and `out` must have [`Layout::num_variables`] entries (otherwise nothing is
    /// written and `false` is returned). A rollout outside the state bounds (braking to a
    /// stop: the repeated deceleration would take the speed below zero) or not finite keeps
    /// the repeated `z_N` (measured: rolling out through the bounds left a blocked-obstacle
    /// stop of `tests/infeasible_situations.rs` creeping at 0.19 m/s with 45 fallbacks).
    pub fn shift_guess(&self, prev: &[f64], out: &mut [f64]) -> bool {
        if !self.layout.shift_guess(prev, out) {
            return false;
        }
        let horizon = self.layout.horizon();
        if horizon == 0 {
            return true;
        }
        let z = M::vector(|i| out[self.layout.state_index(horizon - 1) + i]);
        let c = self.layout.control_index(horizon - 1);
        let next = rk4_step(&self.model, &z, &[out[c], out[c + 1]], self.dt);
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
        true
    }

    /// The corridor excess of step `k = 1..=N` at `w`: how far `(x_k, y_k)` lies outside the
    /// step's corridor, `max(0, a_x x_k + a_y y_k - b)` over both boundaries, m.
    fn step_excess(&self, w: &[f64], k: usize) -> f64 {
        let p = self.api_f64(w, k);
        let st = &self.steps[k - 1];
        corridor_row(&p, &st.planes[0])
            .max(corridor_row(&p, &st.planes[1]))
            .max(0.0)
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

    /// The largest distance outside the corridor of the positions `(x_k, y_k)`,
    /// `k = 1..=N`, of `w`, m, with the step where it occurs (`None` when every position is
    /// inside). With a soft corridor this is what the slacks allowed; with a hard one it is
    /// the corridor part of [`MpcTranscription::max_violation`].
    ///
    /// # Errors
    /// [`EvalError`] if `w` has the wrong length.
    pub fn corridor_excess(&self, w: &[f64]) -> Result<(f64, Option<usize>), EvalError> {
        self.check_len("corridor excess", w)?;
        let mut out = (0.0, None);
        for k in 1..=self.layout.horizon() {
            let e = self.step_excess(w, k);
            if e > out.0 || e.is_nan() {
                out = (e, Some(k));
            }
        }
        Ok(out)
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

    /// The unweighted value of each of the five cost terms at `w` (the soft-corridor
    /// penalty, when present, is not one of them; see [`MpcTranscription::corridor_excess`]).
    ///
    /// # Errors
    /// [`EvalError`] if `w` has the wrong length.
    pub fn cost_terms(&self, w: &[f64]) -> Result<CostTerms, EvalError> {
        self.check_len("cost terms", w)?;
        let mut t = CostTerms::default();
        for (i, st) in self.steps.iter().enumerate() {
            let p = self.api_f64(w, i + 1);
            let vel = self.velocity_f64(w, i + 1);
            let (acc, spd) = state_cost(&p, vel, st, self.speed_term);
            t.accuracy += acc;
            t.speed += spd;
        }
        for k in 0..self.layout.horizon() {
            let (jerk, steer, accel) = control_cost(self.prev_control(w, k), self.control(w, k));
            t.jerk += jerk;
            t.steering += steer;
            t.accel += accel;
        }
        Ok(t)
    }

    /// The largest violation of the constraint and variable bounds at `w`, and where.
    ///
    /// # Errors
    /// [`EvalError`] if the constraints cannot be evaluated at `w`.
    pub fn max_violation(&mut self, w: &[f64]) -> Result<Violation, EvalError> {
        let mut g = std::mem::take(&mut self.scratch.g);
        let result = self.constraints(w, &mut g);
        let mut out = Violation { max: 0.0, at: None };
        if result.is_ok() {
            let (mut lo, mut up) = (
                std::mem::take(&mut self.scratch.lower),
                std::mem::take(&mut self.scratch.upper),
            );
            self.constraint_bounds(&mut lo, &mut up);
            for (row, ((&g, &l), &u)) in g.iter().zip(&lo).zip(&up).enumerate() {
                let v = (l - g).max(g - u);
                if v > out.max {
                    out.max = v;
                    out.at = self.layout.row_kind(row).map(ViolationAt::Row);
                }
            }
            for (i, ((&x, &l), &u)) in w.iter().zip(&self.x_lower).zip(&self.x_upper).enumerate() {
                let v = (l - x).max(x - u);
                if v > out.max {
                    out.max = v;
                    out.at = Some(ViolationAt::Variable(i));
                }
            }
            self.scratch.lower = lo;
            self.scratch.upper = up;
        }
        self.scratch.g = g;
        result.map(|()| out)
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

    fn state_objective<S: Scalar>(&self, p: &[S; 4], vel: Option<[S; 2]>, st: &StepNumbers) -> S {
        let (acc, spd) = state_cost(p, vel, st, self.speed_term);
        acc * self.weights.accuracy + spd * self.weights.speed
    }

    #[inline(always)]
    fn control_objective<S: Scalar>(&self, prev: Option<[S; NU]>, cur: [S; NU]) -> S {
        let (jerk, steer, accel) = control_cost(prev, cur);
        jerk * self.weights.jerk + steer * self.weights.steering + accel * self.weights.accel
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
        let f = rk4_step(&self.model, z, u, self.dt);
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
        accuracy_cost(&p, &self.steps[k - 1]) * (self.weights.accuracy * sigma)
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
        let mut rest = speed_cost(&p, vel, st, self.speed_term) * (self.weights.speed * sigma);
        let rows = self.layout.corridor_rows(k);
        for (side, plane) in st.planes.iter().enumerate() {
            rest = rest + corridor_row(&p, plane) * lambda[rows.start + side];
        }
        rest
    }

    /// The user-constraint part of the Lagrangian of stage `k >= 1`: the multipliers times
    /// the stage's user constraints (functions of `z_k`).
    fn user_lagrangian<S: Scalar>(
        &self,
        z: &M::Vector<S>,
        k: usize,
        lambda: &[f64],
        stack: &mut Vec<S>,
    ) -> S {
        let p = self.model.api_array(z);
        let mut lag = S::constant(0.0);
        let first_user = self.layout.all_user_rows().start;
        for c in self.user_programs(k) {
            let ops = &self.user.ops[self.user.programs[c].clone()];
            let gk = program::evaluate(ops, &p, stack).unwrap_or(S::constant(f64::NAN));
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
    /// and `r.active` (see [`OffsetReduction`]; `K = 1 + r.active.len()`). The corridor rows
    /// are left out: under the reduction's conditions they are affine in the stage inputs.
    fn add_speed_curvature_by_offset<const K: usize, const T: usize>(
        &self,
        r: &OffsetReduction,
        w: &[f64],
        k: usize,
        sigma: f64,
        block: &mut [[f64; NS]; NS],
    ) {
        type D<const K: usize, const T: usize> = Dual2Packed<K, T>;
        let st = &self.steps[k - 1];
        let (z, u) = self.seed(w, k, |v, j| D::<K, T>::variable(v, r.pos[j]));
        let n = D::<K, T>::variable(lateral_offset(&self.api_f64(w, k), st), 0);
        let p = self.model.api_array(&z);
        let vel = self.stage_velocity(k, &z, &u);
        let lag = speed_cost_at(n, &p, vel, st, self.speed_term) * (self.weights.speed * sigma);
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
            let lag = self.control_objective(prev, cur) * sigma;
            let s = &self.structure;
            for e in &s.ctrl_scatter[s.ctrl_start[k]..s.ctrl_start[k + 1]] {
                values[e.idx] += lag.hessian(e.i, e.j);
            }
        }
    }

    fn user_programs(&self, k: usize) -> Range<usize> {
        let rows = self.layout.user_rows(k);
        let first = self.layout.all_user_rows().start;
        rows.start - first..rows.end - first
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

fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|v| !v.is_finite())
}

/// The default starting point: the given guess, else a rollout of the model from `z_init`
/// with zero control.
fn fill_guess<M: VehicleModel>(model: &M, layout: &Layout, data: &ProblemData, w: &mut [f64]) {
    if let Some(g) = &data.initial_guess {
        w.copy_from_slice(g);
    } else {
        let mut z = initial_model_state(model, data);
        let zero = [0.0; NU];
        for k in 0..=layout.horizon() {
            w[layout.state_range(k)].copy_from_slice(z.as_ref());
            if k < layout.horizon() {
                w[layout.control_range(k)].copy_from_slice(&zero);
                z = rk4_step(model, &z, &zero, data.dt);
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
fn initial_model_state<M: VehicleModel>(model: &M, data: &ProblemData) -> M::Vector<f64> {
    match &data.initial_model_state {
        Some(z) if z.len() == M::NX => M::vector(|i| z[i]),
        _ => model.model_state(&data.initial_state),
    }
}

fn validate_model_state<M: VehicleModel>(data: &ProblemData) -> Result<(), DataError> {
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

/// Compiles the user constraints of every step and checks that each evaluates to a finite
/// number at the guess's state for its step.
fn compile_user<M: VehicleModel, const NS: usize>(
    model: &M,
    layout: &Layout,
    data: &ProblemData,
    guess: &[f64],
    out: &mut UserSet<NS>,
) -> Result<(), DataError> {
    out.clear();
    let mut stack = Vec::new();
    let mut trace_stack = Vec::new();
    let z_trace = M::vector(Trace::<NS>::variable);
    let p_trace = model.api_array(&z_trace);
    for (i, step) in data.steps.iter().enumerate() {
        let k = i + 1;
        let s = layout.state_index(k);
        let z = M::vector(|j| guess[s + j]);
        let p = model.api_array(&z);
        for (index, c) in step.constraints.iter().enumerate() {
            let start = out.ops.len();
            c.g()
                .postfix_into(&mut out.ops)
                .map_err(|source| ApiError::Constraint { k, index, source })?;
            let ops = &out.ops[start..];
            let value = program::evaluate(ops, &p, &mut stack).unwrap_or(f64::NAN);
            if !value.is_finite() {
                return Err(ApiError::Constraint {
                    k,
                    index,
                    source: ExprError::NonFiniteValue {
                        value,
                        x: p[0],
                        y: p[1],
                        psi: p[2],
                        v: p[3],
                    },
                }
                .into());
            }
            let trace =
                program::evaluate(ops, &p_trace, &mut trace_stack).unwrap_or_else(Trace::constant);
            out.max_stack = out.max_stack.max(program::stack_depth(ops));
            out.programs.push(start..out.ops.len());
            out.traces.push(trace);
        }
        out.counts.push(step.constraints.len());
    }
    Ok(())
}

fn build_structure<M: VehicleModel, const NS: usize>(
    model: &M,
    layout: &Layout,
    dt: f64,
    user: &UserSet<NS>,
) -> Structure {
    let nx = M::NX;
    // Dynamics: one evaluation of the RK4 step on traces.
    let z = M::vector(Trace::<NS>::variable);
    let u = [Trace::variable(nx), Trace::variable(nx + 1)];
    let f = rk4_step(model, &z, &u, dt);
    let dyn_deps: Vec<u64> = f.as_ref().iter().map(|t| t.dep).collect();
    let dyn_union = f
        .as_ref()
        .iter()
        .fold(Trace::<NS>::constant(), |acc, &t| acc + t);
    // State terms: both speed terms (the pattern must not depend on the choice) and the
    // corridor rows.
    let p = model.api_array(&z);
    let st = StepNumbers {
        center: [0.0; 2],
        heading_cs: [1.0, 0.0],
        normal: [0.0, 1.0],
        curvature: 1.0,
        margin: 1.0,
        deficit_weight: 1.0,
        planes: [HalfPlane {
            ax: 1.0,
            ay: 1.0,
            b: 0.0,
        }; 2],
        v_des: 0.0,
    };
    let (acc, paper) = state_cost(&p, None, &st, SpeedTerm::Paper);
    let (_, vv) = state_cost(&p, None, &st, SpeedTerm::VelocityVector);
    let (_, dir) = state_cost(&p, None, &st, SpeedTerm::Directional);
    let row = corridor_row(&p, &st.planes[0]);
    let state_union = acc + paper + vv + dir + row;
    // Stages with a control: the speed terms through the dynamics' velocity couple z_k and u_k.
    let xdot = model.api_array(&model.dynamics(&z, &u));
    let vel = Some([xdot[0], xdot[1]]);
    let (_, vv_u) = state_cost(&p, vel, &st, SpeedTerm::VelocityVector);
    let (_, dir_u) = state_cost(&p, vel, &st, SpeedTerm::Directional);
    // The dynamics part of the stage Lagrangian alone (RK4 step, lateral acceleration):
    // which inputs have curvature there.
    let mut dyn_part = dyn_union;
    let mut dyn_union = dyn_union + vv_u + dir_u;
    // The model's lateral acceleration, a stage function of (z_k, u_k), when it is limited.
    let mut lateral_dep = [0; 2];
    if !layout.lateral_accel_rows(0).is_empty() {
        let start = model.lateral_accel(&z, &u);
        let end = model.lateral_accel(&f, &u);
        lateral_dep = [start.dep, end.dep];
        dyn_union = dyn_union + start + end;
        dyn_part = dyn_part + start + end;
    }
    let (dyn_active, dyn_pos) = active_inputs(&dyn_part);
    let (acc_active, acc_pos) = active_inputs(&acc);
    let speed_part = paper + vv + dir + row + vv_u + dir_u;
    let (rest_active, rest_pos) = active_inputs(&speed_part);
    let pd = model.api_array(&M::vector(|i| Dual::<NS>::variable(0.0, i)));
    let offset = OffsetReduction::new(&p, &[xdot[0], xdot[1]], &speed_part, [pd[0].eps, pd[1].eps]);
    let (cost_active, cost_pos) = ([acc_active, rest_active], [acc_pos, rest_pos]);
    // Control element over (a_{k-1}, delta_{k-1}, a_k, delta_k).
    let prev = [Trace::<4>::variable(0), Trace::variable(1)];
    let cur = [Trace::<4>::variable(2), Trace::variable(3)];
    let (j, s, a) = control_cost(Some(prev), cur);
    let ctrl = j + s + a;

    let mut structure = Structure {
        dyn_active,
        dyn_pos,
        cost_active,
        cost_pos,
        offset,
        dyn_deps,
        corridor_dep: row.dep,
        lateral_dep,
        dyn_hess: lower_pairs(&dyn_union, NS),
        state_hess: lower_pairs(&state_union, nx),
        ctrl_hess: lower_pairs(&ctrl, 4),
        jacobian: SparsityPattern::empty(0, 0),
        jacobian_base_rows: Vec::new(),
        jacobian_base_cols: Vec::new(),
        hessian: SparsityPattern::empty(0, 0),
        hessian_base_rows: Vec::new(),
        hessian_base_cols: Vec::new(),
        hessian_base: HashMap::new(),
        block_scatter: Vec::new(),
        block_start: Vec::new(),
        ctrl_scatter: Vec::new(),
        ctrl_start: Vec::new(),
    };

    // Jacobian, the part that does not depend on user constraints.
    let (rows, cols) = (
        &mut structure.jacobian_base_rows,
        &mut structure.jacobian_base_cols,
    );
    for i in 0..nx {
        rows.push(i);
        cols.push(layout.state_index(0) + i);
    }
    for k in 0..layout.horizon() {
        for (i, &dep) in structure.dyn_deps.iter().enumerate() {
            let row = layout.dynamics_rows(k).start + i;
            rows.push(row);
            cols.push(layout.state_index(k + 1) + i);
            for jj in bits(dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
        }
    }
    for k in 1..=layout.horizon() {
        for row in layout.corridor_rows(k) {
            for jj in bits(structure.corridor_dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
            if let Some(slack) = layout.slack_index(k) {
                rows.push(row);
                cols.push(slack);
            }
        }
    }

    // Hessian, the part that does not depend on user constraints.
    let mut base = BTreeSet::new();
    for k in 0..=layout.horizon() {
        let s = layout.state_index(k);
        if k < layout.horizon() {
            for &(i, j) in &structure.dyn_hess {
                base.insert((s + i, s + j));
            }
        }
        if k >= 1 {
            for &(i, j) in &structure.state_hess {
                base.insert((s + i, s + j));
            }
        }
    }
    for k in 0..layout.horizon() {
        for &(i, j) in &structure.ctrl_hess {
            if let (Some(gi), Some(gj)) = (ctrl_global(layout, k, i), ctrl_global(layout, k, j)) {
                base.insert((gi, gj));
            }
        }
    }
    for (idx, &(r, c)) in base.iter().enumerate() {
        structure.hessian_base_rows.push(r);
        structure.hessian_base_cols.push(c);
        structure.hessian_base.insert((r, c), idx);
    }
    for k in 0..layout.horizon() {
        structure.ctrl_start.push(structure.ctrl_scatter.len());
        for &(i, j) in &structure.ctrl_hess {
            if let (Some(gi), Some(gj)) = (ctrl_global(layout, k, i), ctrl_global(layout, k, j)) {
                let idx = structure.hessian_base[&(gi, gj)];
                structure.ctrl_scatter.push(Scatter { i, j, idx });
            }
        }
    }
    structure.ctrl_start.push(structure.ctrl_scatter.len());
    rebuild_user_structure(layout, user, &mut structure);
    structure
}

/// The inputs in a (structurally) nonzero Hessian entry of `t`, ascending, and per input
/// its position among them (`usize::MAX` if not one).
fn active_inputs<const N: usize>(t: &Trace<N>) -> (Vec<usize>, Vec<usize>) {
    let active: Vec<usize> = (0..N).filter(|&i| t.hess[i] != 0).collect();
    let mut pos = vec![usize::MAX; N];
    for (a, &i) in active.iter().enumerate() {
        pos[i] = a;
    }
    (active, pos)
}

/// Global index of local input `l` of the control element `k` (`(u_{k-1}, u_k)`).
fn ctrl_global(layout: &Layout, k: usize, l: usize) -> Option<usize> {
    if l < NU {
        (k >= 1).then(|| layout.control_index(k - 1) + l)
    } else {
        Some(layout.control_index(k) + l - NU)
    }
}

/// Rebuilds what depends on the user constraints: the user rows of the Jacobian pattern,
/// the user-only entries of the Hessian pattern, and the per-block Hessian scatter maps.
fn rebuild_user_structure<const NS: usize>(layout: &Layout, user: &UserSet<NS>, s: &mut Structure) {
    let (mut rows, mut cols) = (s.jacobian_base_rows.clone(), s.jacobian_base_cols.clone());
    let first = layout.all_user_rows().start;
    for k in 1..=layout.horizon() {
        for row in layout.user_rows(k) {
            for j in bits(user.traces[row - first].dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + j);
            }
        }
    }
    // Model-owned rows (after the user rows, so their indices move with the user rows'
    // count): lateral acceleration of stage k over (z_k, u_k); steering rate
    // delta_k - delta_{k-1} (k = 0: delta_0 alone).
    for k in 0..layout.horizon() {
        for (row, &dep) in layout.lateral_accel_rows(k).zip(&s.lateral_dep) {
            for jj in bits(dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
        }
    }
    for k in 0..layout.horizon() {
        if let Some(row) = layout.steer_rate_row(k) {
            if k >= 1 {
                rows.push(row);
                cols.push(layout.control_index(k - 1) + 1);
            }
            rows.push(row);
            cols.push(layout.control_index(k) + 1);
        }
    }
    s.jacobian =
        SparsityPattern::try_new(layout.num_constraints(), layout.num_variables(), rows, cols)
            .unwrap_or_else(|_| {
                SparsityPattern::empty(layout.num_constraints(), layout.num_variables())
            });

    let (mut hrows, mut hcols) = (s.hessian_base_rows.clone(), s.hessian_base_cols.clone());
    let mut extra: HashMap<(usize, usize), usize> = HashMap::new();
    s.block_scatter.clear();
    s.block_start.clear();
    let nx = layout.nx();
    for k in 0..=layout.horizon() {
        s.block_start.push(s.block_scatter.len());
        let base = layout.state_index(k);
        let mut local = BTreeSet::new();
        if k < layout.horizon() {
            local.extend(s.dyn_hess.iter().copied());
        }
        if k >= 1 {
            local.extend(s.state_hess.iter().copied());
            let first_row = layout.all_user_rows().start;
            for row in layout.user_rows(k) {
                let t = &user.traces[row - first_row];
                for i in 0..nx {
                    for j in 0..=i {
                        if t.hessian_has(i, j) {
                            local.insert((i, j));
                        }
                    }
                }
            }
        }
        for (i, j) in local {
            let key = (base + i, base + j);
            let idx = match s.hessian_base.get(&key) {
                Some(&idx) => idx,
                None => *extra.entry(key).or_insert_with(|| {
                    hrows.push(key.0);
                    hcols.push(key.1);
                    hrows.len() - 1
                }),
            };
            s.block_scatter.push(Scatter { i, j, idx });
        }
    }
    s.block_start.push(s.block_scatter.len());
    s.hessian = SparsityPattern::try_new_lower(layout.num_variables(), hrows, hcols)
        .unwrap_or_else(|_| SparsityPattern::empty(layout.num_variables(), layout.num_variables()));
}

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
                set(row, if free { f64::INFINITY } else { rate * self.dt });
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
            total += self.control_objective(self.prev_control(w, k), self.control(w, k));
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
            let l = self.control_objective(prev, cur);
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
            let f = rk4_step(&self.model, &z, &self.control(w, k), self.dt);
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
            g[rows.start] = corridor_row(&p, &st.planes[0]) - slack;
            g[rows.start + 1] = corridor_row(&p, &st.planes[1]) - slack;
            for c in self.user_programs(k) {
                let ops = &self.user.ops[self.user.programs[c].clone()];
                g[first_user + c] =
                    program::evaluate(ops, &p, &mut self.scratch.stack_f64).unwrap_or(f64::NAN);
            }
        }
        for k in 0..self.layout.horizon() {
            let rows = self.layout.lateral_accel_rows(k);
            if !rows.is_empty() {
                let s = self.layout.state_index(k);
                let z = M::vector(|i| w[s + i]);
                let u = self.control(w, k);
                let f = rk4_step(&self.model, &z, &u, self.dt);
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
                format!("row {row} ({:?}) is {}", self.layout.row_kind(row), g[row]),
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
        let nx = M::NX;
        let mut at = 0;
        for v in values.iter_mut().take(nx) {
            *v = 1.0;
        }
        at += nx;
        for k in 0..self.layout.horizon() {
            let (z, u) = self.seed(w, k, Dual::<NS>::variable);
            let f = rk4_step(&self.model, &z, &u, self.dt);
            for (fi, &dep) in f.as_ref().iter().zip(&self.structure.dyn_deps) {
                values[at] = 1.0;
                at += 1;
                for j in bits(dep) {
                    values[at] = -fi.eps[j];
                    at += 1;
                }
            }
        }
        let corridor_dep = self.structure.corridor_dep;
        for (i, st) in self.steps.iter().enumerate() {
            let (z, _) = self.seed(w, i + 1, |v, j| {
                if j < nx {
                    Dual::<NS>::variable(v, j)
                } else {
                    Dual::constant(v)
                }
            });
            let p = self.model.api_array(&z);
            let soft = self.layout.has_corridor_slacks();
            for plane in &st.planes {
                let r = corridor_row(&p, plane);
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
        for k in 1..=self.layout.horizon() {
            let programs = self.user_programs(k);
            if programs.is_empty() {
                continue;
            }
            let (z, _) = self.seed(w, k, |v, j| {
                if j < nx {
                    Dual::<NS>::variable(v, j)
                } else {
                    Dual::constant(v)
                }
            });
            let p = self.model.api_array(&z);
            for c in programs {
                let ops = &self.user.ops[self.user.programs[c].clone()];
                let gk = program::evaluate(ops, &p, &mut self.scratch.stack_dual)
                    .unwrap_or(Dual::constant(f64::NAN));
                for j in bits(self.user.traces[c].dep) {
                    values[at] = gk.eps[j];
                    at += 1;
                }
            }
        }
        if !self.layout.lateral_accel_rows(0).is_empty() {
            for k in 0..self.layout.horizon() {
                let (z, u) = self.seed(w, k, Dual::<NS>::variable);
                let f = rk4_step(&self.model, &z, &u, self.dt);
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
        }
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
        debug_assert_eq!(at, nnz);
        if let Some(i) = first_non_finite(values) {
            let (r, c) = (
                self.structure.jacobian.rows()[i],
                self.structure.jacobian.cols()[i],
            );
            return Err(EvalError::new(
                "jacobian",
                format!(
                    "entry ({r}, {c}) of row {:?} is {}",
                    self.layout.row_kind(r),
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
        values.fill(0.0);
        let horizon = self.layout.horizon();
        let mut stack = std::mem::take(&mut self.scratch.stack_dual2);
        for k in 0..=horizon {
            let mut block = [[0.0; NS]; NS];
            if k < horizon {
                // Monomorphised for a few sizes: 4 for the kinematic bicycle (psi, v, a,
                // delta), 6 for the dynamic one (x, y enter linearly).
                match self.structure.dyn_active.len() {
                    0 => {}
                    1..=3 => self.add_dynamics_curvature::<3, 6>(w, k, lambda, &mut block),
                    4 => self.add_dynamics_curvature::<4, 10>(w, k, lambda, &mut block),
                    5 => self.add_dynamics_curvature::<5, 15>(w, k, lambda, &mut block),
                    6 => self.add_dynamics_curvature::<6, 21>(w, k, lambda, &mut block),
                    7 => self.add_dynamics_curvature::<7, 28>(w, k, lambda, &mut block),
                    8 => self.add_dynamics_curvature::<8, 36>(w, k, lambda, &mut block),
                    _ => self.add_dynamics_curvature_full(w, k, lambda, &mut block),
                }
            }
            if k >= 1 {
                // The speed part by the lateral offset where the model allows it (4 inputs
                // for both bicycles instead of 5); the accuracy part and the others directly.
                let by_offset = match &self.structure.offset {
                    Some(r) if r.active.len() <= 5 => {
                        match r.active.len() {
                            0 => self
                                .add_speed_curvature_by_offset::<1, 1>(r, w, k, sigma, &mut block),
                            1 => self
                                .add_speed_curvature_by_offset::<2, 3>(r, w, k, sigma, &mut block),
                            2 => self
                                .add_speed_curvature_by_offset::<3, 6>(r, w, k, sigma, &mut block),
                            3 => self
                                .add_speed_curvature_by_offset::<4, 10>(r, w, k, sigma, &mut block),
                            4 => self
                                .add_speed_curvature_by_offset::<5, 15>(r, w, k, sigma, &mut block),
                            _ => self
                                .add_speed_curvature_by_offset::<6, 21>(r, w, k, sigma, &mut block),
                        }
                        true
                    }
                    _ => false,
                };
                for which in 0..2 {
                    if which == 1 && by_offset {
                        continue;
                    }
                    match self.structure.cost_active[which].len() {
                        0 => {}
                        1..=2 => {
                            self.add_cost_curvature::<2, 3>(w, k, which, sigma, lambda, &mut block)
                        }
                        3 => {
                            self.add_cost_curvature::<3, 6>(w, k, which, sigma, lambda, &mut block)
                        }
                        4 => {
                            self.add_cost_curvature::<4, 10>(w, k, which, sigma, lambda, &mut block)
                        }
                        5 => {
                            self.add_cost_curvature::<5, 15>(w, k, which, sigma, lambda, &mut block)
                        }
                        6 => {
                            self.add_cost_curvature::<6, 21>(w, k, which, sigma, lambda, &mut block)
                        }
                        _ => {
                            let (z, u) = self.seed(w, k, Dual2::<NS>::variable);
                            let lag = if which == 0 {
                                self.accuracy_lagrangian(&z, k, sigma)
                            } else {
                                self.speed_lagrangian(&z, &u, k, sigma, lambda)
                            };
                            add_full(&mut block, &lag);
                        }
                    }
                }
                if !self.user_programs(k).is_empty() {
                    // Functions of z_k only (the control, if any, is seeded but unused).
                    let (z, _) = self.seed(w, k, Dual2::<NS>::variable);
                    let lag = self.user_lagrangian(&z, k, lambda, &mut stack);
                    add_full(&mut block, &lag);
                }
            }
            let s = &self.structure;
            for e in &s.block_scatter[s.block_start[k]..s.block_start[k + 1]] {
                values[e.idx] += block[e.i][e.j];
            }
        }
        self.scratch.stack_dual2 = stack;
        self.add_control_curvature(w, sigma, values);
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

#[cfg(test)]
mod tests {
    //! The Hessian with the dynamics part over its active inputs only against the previous
    //! evaluation (one `Dual2` over all stage inputs of the whole stage Lagrangian) on random
    //! points, entry by entry.

    use super::*;
    use crate::data::CorridorConstraint;
    use corridor_api::{Constraint, CorridorSample, Expr, State};
    use corridor_models::{
        DynamicBicycle, DynamicParams, Geometry, KinematicBicycle, Limits, VehicleModel,
    };

    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * unit
        }
    }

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
                let lag = self.control_objective(prev, cur) * sigma;
                let s = &self.structure;
                for e in &s.ctrl_scatter[s.ctrl_start[k]..s.ctrl_start[k + 1]] {
                    values[e.idx] += lag.hess[e.i][e.j];
                }
            }
        }
    }

    fn limits() -> Limits {
        Limits {
            lateral_accel_max_mps2: Some(3.0),
            steer_rate_max_radps: Some(0.5),
            ..Limits::PAPER
        }
    }

    fn corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
        let xc = x + s;
        CorridorSample::new(xc, 2.0 * (0.1 * xc).sin(), 0.2 * (0.1 * xc).cos(), 2.5, 2.0)
    }

    fn data(speed_term: SpeedTerm, soft: bool, horizon: usize) -> ProblemData {
        let mut data = ProblemData::on_road(
            State::new(1.0, 0.3, 0.1, 9.0),
            &corridor,
            10.0,
            horizon,
            0.075,
            1.0,
        );
        data.speed_term = speed_term;
        if soft {
            data.corridor = CorridorConstraint::Soft { penalty: 40.0 };
        }
        data.previous_control = Some(corridor_api::Control::new(0.3, -0.02));
        data.directional_margin_mps = 0.5;
        data.directional_deficit_weight = 1.5;
        for (i, step) in data.steps.iter_mut().enumerate() {
            step.curvature = [0.03, -0.05, 0.0, 0.08, -0.02][i % 5];
            if i % 2 == 0 {
                step.constraints
                    .push(Constraint::keep_out_circle(15.0, 1.0, 1.5));
            }
            step.constraints.push(Constraint::custom(
                Expr::y().atan2(Expr::x() + 50.0) * Expr::v() - Expr::psi().sin() * Expr::x(),
            ));
        }
        data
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

    /// The directional speed term at the last step (velocity along the yaw) of a straight
    /// corridor along +x with desired speed 8 m/s, for a car at the centre with heading error
    /// `theta` (rad) and speed `v` (m/s).
    fn directional(v: f64, theta: f64, deficit_weight: f64) -> f64 {
        let st = StepNumbers {
            center: [0.0; 2],
            heading_cs: [1.0, 0.0],
            normal: [0.0, 1.0],
            curvature: 0.0,
            margin: 0.0,
            deficit_weight,
            planes: [HalfPlane {
                ax: 0.0,
                ay: 1.0,
                b: 2.5,
            }; 2],
            v_des: 8.0,
        };
        state_cost(&[0.0, 0.0, theta, v], None, &st, SpeedTerm::Directional).1
    }

    #[test]
    fn spending_speed_sideways_at_a_progress_deficit_costs_in_proportion_to_it() {
        // Behind a slower car progress is pinned at 5 m/s (deficit P = 3 m/s): keeping more
        // speed by pointing off the road (v cos theta = 5) must cost more than driving straight
        // at 5 m/s, by at least 2 w P D (D = v - 5 the speed that makes no progress).
        let w = 0.5;
        let straight = directional(5.0, 0.0, w);
        for v in [5.25_f64, 5.5, 6.0, 7.0, 8.0, 9.0] {
            let theta = (5.0_f64 / v).acos();
            let extra = directional(v, theta, w) - straight;
            let d = v - 5.0;
            assert!(extra >= 2.0 * w * 3.0 * d * 0.99, "v = {v}: extra {extra}");
            // Without the weight the term is flat along this valley up to the desired speed
            // (to 2 eps D): weaving at the desired speed would cost no more than braking to
            // the lead's.
            if v <= 8.0 {
                let flat = directional(v, theta, 0.0) - directional(5.0, 0.0, 0.0);
                assert!(
                    flat.abs() <= 2.0 * DIRECTIONAL_EPSILON_MPS * d + 1e-9,
                    "v = {v}: {flat}"
                );
            }
        }
    }

    #[test]
    fn no_heading_error_lowers_the_directional_term() {
        // At a deficit, at the desired speed and above it: turning away from the road's
        // direction at a given speed never lowers the term.
        for w in [0.0, 0.5, 2.0] {
            for v in [3.0, 7.9, 8.0, 8.1, 12.0] {
                let straight = directional(v, 0.0, w);
                for theta in [0.01, 0.1, 0.3, 0.7, 1.2, -0.4] {
                    let turned = directional(v, theta, w);
                    assert!(
                        turned >= straight,
                        "w {w} v {v} theta {theta}: {turned} < {straight}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_deficit_weight_leaves_a_lane_change_cheap() {
        // At the desired speed there is no progress deficit but the smoothed one (`q ~ eps/2
        // + D/2`): a 0.1 rad heading error (D = 0.04 m/s) costs about 30 % more with w = 0.5,
        // where the margin m = 0.5 m/s (which narrowed the double lane change's trade-off)
        // costs 5 times as much.
        let base = directional(8.0, 0.1, 0.0);
        let with = directional(8.0, 0.1, 0.5);
        assert!(with > base && with <= base * 1.4, "{base} -> {with}");
        let d = 8.0 * (1.0 - 0.1_f64.cos());
        let with_margin = base + 2.0 * 0.5 * d;
        assert!(with_margin >= 4.0 * base, "{base} -> margin {with_margin}");
    }

    #[test]
    fn curvature_inputs_of_the_parts_are_the_nonlinear_ones() {
        // Kinematic bicycle (x, y, psi, v | a, delta): x and y enter the RK4 step linearly;
        // the speed term sees x and y (its centre-line factor exp(kappa n)), psi, v and,
        // through the velocity, delta.
        let d = data(SpeedTerm::Directional, true, 4);
        let kin = KinematicBicycle::new(2.67, 2.10, limits()).unwrap();
        let s = MpcTranscription::<_, 6>::new(kin, &d).unwrap().structure;
        assert_eq!(s.dyn_active, [2, 3, 4, 5]);
        assert_eq!(s.cost_active, [vec![0, 1], vec![0, 1, 2, 3, 5]]);
        assert_eq!(s.dyn_pos, [usize::MAX, usize::MAX, 0, 1, 2, 3]);
        // Dynamic bicycle (x, y, psi, v_x, v_y, r | a, delta): its velocity does not depend
        // on the yaw rate or the control.
        let s = MpcTranscription::<_, 8>::new(dynamic(), &d)
            .unwrap()
            .structure;
        assert_eq!(s.dyn_active, [2, 3, 4, 5, 6, 7]);
        assert_eq!(s.cost_active, [vec![0, 1], vec![0, 1, 2, 3, 4]]);
        // The speed part by the lateral offset: x and y only through it.
        let r = s
            .offset
            .expect("the dynamic bicycle allows the offset reduction");
        assert_eq!((r.position_inputs, r.active), (vec![0, 1], vec![2, 3, 4]));
        assert_eq!(r.position_grad[..3], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]);
        let kin = KinematicBicycle::new(2.67, 2.10, limits()).unwrap();
        let r = MpcTranscription::<_, 6>::new(kin, &d)
            .unwrap()
            .structure
            .offset
            .expect("the kinematic bicycle allows the offset reduction");
        assert_eq!((r.position_inputs, r.active), (vec![0, 1], vec![2, 3, 5]));
        assert_eq!(r.pos, [usize::MAX, usize::MAX, 1, 2, usize::MAX, 3]);
    }

    fn dynamic() -> DynamicBicycle {
        DynamicBicycle::new(
            Geometry {
                l_f_m: 1.2,
                l_r_m: 1.6,
            },
            DynamicParams {
                mass_kg: 1500.0,
                yaw_inertia_kgm2: 2500.0,
                cornering_stiffness_front_n_per_rad: 80_000.0,
                cornering_stiffness_rear_n_per_rad: 90_000.0,
            },
            limits(),
        )
        .unwrap()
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
