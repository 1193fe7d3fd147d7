//! The per-step data of one MPC problem, explicit and serializable.

use crate::grid::TimeGrid;
use corridor_api::{ApiError, Constraint, Control, CorridorSample, State};
use corridor_models::Limits;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Weights of the paper's cost (eq. 7):
/// `J = accuracy J_accuracy + speed J_speed + jerk J_jerk + steering J_steering + accel J_accel`.
///
/// Each term's units (so each weight's are 1 / that):
/// - `J_accuracy = sum_{k=1..N} ||(x_k, y_k) - (x_c,k, y_c,k)||²`, m².
/// - `J_speed`, (m/s)², see [`SpeedTerm`].
/// - `J_jerk = sum_{k=1..N-1} (a_k - a_{k-1})²`, (m/s²)² (plus `(a_0 - a_prev)²` when a
///   previous control is given).
/// - `J_steering = sum_{k=1..N-1} (delta_k - delta_{k-1})²` with `delta` in **degrees**, deg²
///   (plus `(delta_0 - delta_prev)²` when a previous control is given).
/// - `J_accel = sum_{k=0..N-1} a_k²`, (m/s²)².
///
/// All weights must be finite and non-negative.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostWeights {
    /// Weight of `J_accuracy`, 1/m².
    pub accuracy: f64,
    /// Weight of `J_speed`, 1/(m/s)².
    pub speed: f64,
    /// Weight of `J_jerk`, 1/(m/s²)².
    pub jerk: f64,
    /// Weight of `J_steering`, 1/deg².
    pub steering: f64,
    /// Weight of `J_accel`, 1/(m/s²)².
    pub accel: f64,
}

impl CostWeights {
    /// The paper's weighting (section VI-A) with comfort weight `a`:
    /// `J = J_accuracy + 1e3 J_speed + a (10 J_jerk + J_steering + 10 J_accel)`.
    pub fn paper(a: f64) -> Self {
        Self {
            accuracy: 1.0,
            speed: 1e3,
            jerk: 10.0 * a,
            steering: a,
            accel: 10.0 * a,
        }
    }

    fn validate(&self) -> Result<(), DataError> {
        for (name, value) in [
            ("accuracy", self.accuracy),
            ("speed", self.speed),
            ("jerk", self.jerk),
            ("steering", self.steering),
            ("accel", self.accel),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(DataError::InvalidWeight { name, value });
            }
        }
        Ok(())
    }
}

impl Default for CostWeights {
    /// The paper's weighting with comfort weight `a = 1`.
    fn default() -> Self {
        Self::paper(1.0)
    }
}

/// Which speed term `J_speed` to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedTerm {
    /// The paper's eq. 4: `sum_{k=1..N} (v_k - v_des,k)²`.
    #[default]
    Paper,
    /// `sum_{k=1..N} || vel_k - v_des,k (cos psi_c,k, sin psi_c,k) ||²`, with `vel_k` the
    /// velocity `(xdot, ydot)` of the reference point from the model's dynamics at
    /// `(z_k, u_k)` (its direction of travel, which differs from the yaw by the slip angle; at
    /// `k = N`, where no control follows, `v_N (cos psi_N, sin psi_N)`): the squared distance
    /// between the actual velocity vector and the desired one along the corridor heading. Driving off the road's direction never lowers it, but it also
    /// penalises every heading deviation with the (large) speed weight.
    VelocityVector,
    /// `sum_{k=1..N} e_k² + D_k² + 2 (sqrt(e_k² + eps²) + m + w q_k) D_k` with
    /// `e_k = g_k v_k - v_des,k`, `D_k = g_k (v_k - vel_k . desired direction_k)` (the progress
    /// lost to the direction error; `vel_k` as for [`SpeedTerm::VelocityVector`]),
    /// `eps` = [`DIRECTIONAL_EPSILON_MPS`](crate::DIRECTIONAL_EPSILON_MPS), the margin
    /// `m` = [`ProblemData::directional_margin_mps`] (default 0), the progress deficit
    /// `q_k = (P_k + sqrt(P_k² + eps²)) / 2 ~ max(0, P_k)` with `P_k = D_k - e_k` (= `v_des` minus
    /// the progress rate `g v - D`) and its weight `w` =
    /// [`ProblemData::directional_deficit_weight`] (default 0; the planner leaves both at 0, its
    /// longitudinal stage having removed the deficit they were meant to price). Without `w` the term is flat along "same progress, more speed
    /// spent sideways" (`e² + D² + 2|e| D = P²` when `e < 0`), so behind a slower car weaving at
    /// the desired speed costs no more than braking to the lead's; with it that costs
    /// `2 w P D` more, while at the desired speed on a free road (`P ~ D`) a heading error
    /// pays only `~ w (eps + D) D` more. Speeds are measured as
    /// rates of progress along the centre line: `g_k = exp(kappa_k n_k)`, with `n_k` the
    /// lateral offset from the corridor sample (m, left positive) and `kappa_k` its
    /// [`StepData::curvature`], is to first order the factor `1 / (1 - kappa n)` by which a
    /// speed along the road at that offset moves the centre-line point, and
    /// `(1 - kappa n) g <= 1` makes an offset at a given centre-line progress cost a little
    /// more, never less (on a bend the outside edge does not let the car keep more speed).
    /// The term is at least `max(e², (progress - v_des)²) + 2 m D`: keeping the speed while
    /// making less progress (weaving behind a slower car) and turning instead of braking (a
    /// stop line) are strictly worse than driving straight at that progress. Along the road
    /// of a straight corridor (`D = 0`, `g = 1`) it equals [`SpeedTerm::Paper`], and near
    /// `v = v_des` a heading error costs only `~ (eps + m) v theta²`, so lateral manoeuvres
    /// stay cheap. Smooth.
    Directional,
}

/// How the corridor rows enter the NLP.
///
/// - [`CorridorConstraint::Hard`]: `a_x x_k + a_y y_k - b <= 0`, the paper's section V.
/// - [`CorridorConstraint::Soft`]: an exact (L1) penalty. One slack `s_k >= 0` (m) per step
///   `k = 1..=N`, shared by the step's two boundary rows, which become
///   `a_x x_k + a_y y_k - b - s_k <= 0`, and the objective gains `penalty * sum_k s_k`.
///   Because the penalty is linear it is *exact*: when the hard problem is feasible and
///   `penalty` exceeds the largest corridor multiplier of its solution, that solution (with
///   `s = 0`) is a solution of the soft problem too. When the hard problem is infeasible
///   (the car starts outside the corridor, or cannot stay inside), the soft one still has a
///   solution, which leaves the corridor by as little, summed over the horizon, as the other
///   terms allow. Only the corridor is softened: user constraints (keep-out circles, stop
///   lines, gaps) stay hard.
///
/// One slack per step rather than per half-plane: at most one side of a step can be
/// violated (the widths are positive, so the two half-planes overlap), so a second slack
/// would always be zero at a solution; one per step keeps `n` smaller, and `s_k` is directly
/// the step's distance outside the corridor along the boundary normal, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CorridorConstraint {
    /// Hard corridor rows (the paper's formulation).
    #[default]
    Hard,
    /// Soft corridor rows with an exact L1 penalty.
    Soft {
        /// Objective cost per metre of slack per step, `rho` (units of `J` per m); must be
        /// finite and positive.
        penalty: f64,
    },
}

impl CorridorConstraint {
    /// Whether the corridor is soft (has slacks).
    pub fn is_soft(&self) -> bool {
        matches!(self, CorridorConstraint::Soft { .. })
    }

    /// The penalty `rho` (0 for a hard corridor).
    pub fn penalty(&self) -> f64 {
        match *self {
            CorridorConstraint::Hard => 0.0,
            CorridorConstraint::Soft { penalty } => penalty,
        }
    }
}

/// Which points of the vehicle the corridor rows keep inside the corridor.
///
/// - [`CorridorFootprint::ReferencePoint`]: the model's reference point `(x_k, y_k)`, two rows
///   per step (the paper's section V).
/// - [`CorridorFootprint::Rectangle`]: the body rectangle around the reference point, aligned
///   with the heading `psi_k`: its two left corners against the left boundary and its two
///   right corners against the right one, four rows per step, each
///   `a · (p_k + R(psi_k) o) - b <= 0` with `o` the corner in the body frame. A convex
///   polygon is inside a half-plane exactly when its corners are, and for a heading within
///   90° of the corridor's the left corners are the leftmost, so the rows are exact for any
///   vehicle not driving backwards along the road. They are nonlinear in `psi_k` only (its
///   second derivative enters the Hessian of the Lagrangian).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CorridorFootprint {
    /// The reference point alone.
    #[default]
    ReferencePoint,
    /// The body rectangle.
    Rectangle {
        /// From the reference point forward to the front bumper, m (> 0).
        front_m: f64,
        /// From the reference point back to the rear bumper, m (> 0).
        rear_m: f64,
        /// Half the body's width, m (> 0).
        half_width_m: f64,
    },
}

impl CorridorFootprint {
    /// The body-frame points `(forward, left)` (m) each corridor row of a step keeps inside:
    /// the left boundary's rows first, then the right one's. One point per side for the
    /// reference point, two (front and rear corner) for a rectangle.
    pub fn row_points(&self) -> impl Iterator<Item = [f64; 2]> {
        let points = match *self {
            CorridorFootprint::ReferencePoint => [[0.0, 0.0]; 4],
            CorridorFootprint::Rectangle {
                front_m,
                rear_m,
                half_width_m: w,
            } => [[front_m, w], [-rear_m, w], [front_m, -w], [-rear_m, -w]],
        };
        points.into_iter().take(2 * self.points_per_side())
    }

    /// Corridor rows per side of a step: 1 or 2.
    pub fn points_per_side(&self) -> usize {
        match self {
            CorridorFootprint::ReferencePoint => 1,
            CorridorFootprint::Rectangle { .. } => 2,
        }
    }

    fn validate(&self) -> Result<(), DataError> {
        if let CorridorFootprint::Rectangle {
            front_m,
            rear_m,
            half_width_m,
        } = *self
        {
            for (name, value) in [
                ("front_m", front_m),
                ("rear_m", rear_m),
                ("half_width_m", half_width_m),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(DataError::InvalidFootprint { name, value });
                }
            }
        }
        Ok(())
    }
}

/// What the planner knows about horizon step `k` (1-based).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepData {
    /// The corridor sample: centre point `(x_c, y_c)` (m), heading `psi_c` (rad), left and
    /// right distances (m). Its two boundary half-planes
    /// ([`CorridorSample::boundaries`]) constrain `(x_k, y_k)`.
    pub corridor: CorridorSample,
    /// `v_des,k`, m/s.
    pub desired_speed: f64,
    /// Inequalities `g(z_k) <= 0` from `constraint_generator`.
    #[serde(default)]
    pub constraints: Vec<Constraint>,
    /// Direction of the desired velocity `v_des,k` for the speed terms that use a direction
    /// ([`SpeedTerm::VelocityVector`], [`SpeedTerm::Directional`]), rad; `None`: the corridor
    /// heading `psi_c,k`. (The planner's default formulation points it back towards the centre
    /// line.) Must be finite.
    #[serde(default)]
    pub desired_heading: Option<f64>,
    /// `kappa_k`: curvature of the centre line at the corridor sample, 1/m (positive when it
    /// turns left, 0 on a straight road). [`SpeedTerm::Directional`] uses it to measure
    /// progress along the centre line rather than along the corridor heading at the car's
    /// lateral offset (see there); the other speed terms ignore it. Must be finite.
    #[serde(default)]
    pub curvature: f64,
    /// The corridor at the body's front and rear stations, for the rectangle footprint's
    /// corner rows ([`BodyStations`]); `None`: every corner row uses `corridor`. Only with
    /// [`CorridorFootprint::Rectangle`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_corridor: Option<BodyStations>,
}

/// The corridor sampled where the body's front and rear are at one step (the reference
/// point's arc length plus the front overhang, and minus the rear one): the rectangle's front
/// corners keep inside `front`'s boundaries, its rear corners inside `rear`'s. Why: on a bend
/// a boundary's tangent at the reference point's station lies outside the outer boundary a
/// few metres along (by about `d² / 2R`), so a long body's corners held by it leave the road.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyStations {
    /// The corridor at the front bumper's station.
    pub front: CorridorSample,
    /// The corridor at the rear bumper's station.
    pub rear: CorridorSample,
}

/// One MPC problem, written down completely: it can be stored as JSON and solved without the
/// three callables.
///
/// The horizon is `N = steps.len()`; `steps[k - 1]` holds step `k = 1..=N`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProblemData {
    /// The time grid: in JSON `"dt"` (a uniform step, s; the paper: 0.075) or `"intervals"`
    /// (one per stage, s; see [`TimeGrid`]).
    #[serde(flatten)]
    pub grid: TimeGrid,
    /// The measured state the plan starts from, as higher-level software sees it.
    pub initial_state: State,
    /// The full measured model state `z_init` (length `nx`), for a model with more states
    /// than the API's four (the dynamic bicycle's lateral velocity and yaw rate); its API
    /// state is `initial_state`. `None`: `z_init` is the model's
    /// [`model_state`](corridor_models::VehicleModel::model_state) of `initial_state`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_model_state: Option<Vec<f64>>,
    /// The control applied during the previous period; when given, the jerk and steering
    /// terms also penalise the change from it to `u_0`.
    #[serde(default)]
    pub previous_control: Option<Control>,
    /// Steps `k = 1..=N`.
    pub steps: Vec<StepData>,
    /// Cost weights.
    #[serde(default)]
    pub weights: CostWeights,
    /// Which speed term.
    #[serde(default)]
    pub speed_term: SpeedTerm,
    /// Starting point `w` for the solver (length `n`, see [`crate::Layout`]); `None`: a
    /// rollout of the model from `z_init` with zero control.
    #[serde(default)]
    pub initial_guess: Option<Vec<f64>>,
    /// Hard or soft corridor rows (hard when absent).
    #[serde(default)]
    pub corridor: CorridorConstraint,
    /// Which points of the vehicle the corridor rows keep inside (the reference point when
    /// absent).
    #[serde(default)]
    pub footprint: CorridorFootprint,
    /// The margin `m` of [`SpeedTerm::Directional`], m/s (`>= 0`, 0 when absent; the other
    /// speed terms ignore it).
    #[serde(default)]
    pub directional_margin_mps: f64,
    /// The progress-deficit weight `w` of [`SpeedTerm::Directional`], dimensionless (`>= 0`,
    /// 0 when absent; the other speed terms ignore it).
    #[serde(default)]
    pub directional_deficit_weight: f64,
}

/// Default horizon (the paper): 30 steps.
pub const PAPER_HORIZON: usize = 30;
/// Default time step (the paper): 0.075 s.
pub const PAPER_DT: f64 = 0.075;

impl ProblemData {
    /// Horizon `N`.
    pub fn horizon(&self) -> usize {
        self.steps.len()
    }

    /// Problem data for one MPC step on a road given as a corridor callable: step `k` asks
    /// the corridor for the sample at offset `s = v_des * k * dt` ahead of the initial
    /// position (cumulative desired travel), with a constant desired speed and no user
    /// constraints. Weights: the paper's with comfort weight `a`.
    pub fn on_road(
        initial_state: State,
        corridor: &dyn corridor_api::DriveableCorridor,
        desired_speed: f64,
        horizon: usize,
        dt: f64,
        comfort: f64,
    ) -> Self {
        let steps = (1..=horizon)
            .map(|k| StepData {
                body_corridor: None,
                corridor: corridor.driveable_corridor(
                    initial_state.x,
                    initial_state.y,
                    desired_speed * k as f64 * dt,
                ),
                desired_speed,
                constraints: Vec::new(),
                desired_heading: None,
                curvature: 0.0,
            })
            .collect();
        Self {
            grid: TimeGrid::Uniform { dt },
            initial_state,
            initial_model_state: None,
            previous_control: None,
            steps,
            weights: CostWeights::paper(comfort),
            speed_term: SpeedTerm::Paper,
            initial_guess: None,
            corridor: CorridorConstraint::Hard,
            footprint: CorridorFootprint::ReferencePoint,
            directional_margin_mps: 0.0,
            directional_deficit_weight: 0.0,
        }
    }

    /// [`ProblemData::on_road`] on the time grid `grid` (`horizon` stages): step `k` asks the
    /// corridor at `s = v_des t_k` ([`TimeGrid::time`]).
    pub fn on_road_with_grid(
        initial_state: State,
        corridor: &dyn corridor_api::DriveableCorridor,
        desired_speed: f64,
        grid: TimeGrid,
        horizon: usize,
        comfort: f64,
    ) -> Self {
        let mut data = Self::on_road(initial_state, corridor, desired_speed, 0, 1.0, comfort);
        data.steps = (1..=horizon)
            .map(|k| StepData {
                body_corridor: None,
                corridor: corridor.driveable_corridor(
                    initial_state.x,
                    initial_state.y,
                    desired_speed * grid.time(k),
                ),
                desired_speed,
                constraints: Vec::new(),
                desired_heading: None,
                curvature: 0.0,
            })
            .collect();
        data.grid = grid;
        data
    }

    /// Checks everything except the constraint expressions (which the transcription
    /// compiles and checks): `N >= 1`, the time grid (`dt`, or one finite and positive
    /// interval per stage), finite states and
    /// controls, valid corridor samples, desired speeds finite and inside the vehicle's
    /// speed limits, weights finite and non-negative, a guess of length `n_variables`
    /// with finite entries.
    ///
    /// # Errors
    /// The first [`DataError`] found, naming the step `k` and the value.
    pub fn validate_numbers(&self, limits: &Limits, n_variables: usize) -> Result<(), DataError> {
        if self.steps.is_empty() {
            return Err(DataError::EmptyHorizon);
        }
        self.grid.validate(self.steps.len())?;
        self.initial_state.validate()?;
        if let Some(u) = self.previous_control {
            for (field, value) in [("accel", u.accel), ("steer", u.steer)] {
                if !value.is_finite() {
                    return Err(DataError::NonFinitePreviousControl { field, value });
                }
            }
        }
        for (i, step) in self.steps.iter().enumerate() {
            let k = i + 1;
            step.corridor.validate(k)?;
            if let Some(b) = &step.body_corridor {
                if self.footprint == CorridorFootprint::ReferencePoint {
                    return Err(DataError::BodyCorridorWithoutBody { k });
                }
                b.front.validate(k)?;
                b.rear.validate(k)?;
            }
            let v = step.desired_speed;
            if !v.is_finite() {
                return Err(ApiError::NonFiniteDesiredSpeed { k, value: v }.into());
            }
            if v < limits.speed_min_mps || v > limits.speed_max_mps {
                return Err(ApiError::DesiredSpeedOutOfRange {
                    k,
                    value: v,
                    min: limits.speed_min_mps,
                    max: limits.speed_max_mps,
                }
                .into());
            }
            if let Some(h) = step.desired_heading.filter(|h| !h.is_finite()) {
                return Err(DataError::NonFiniteDesiredHeading { k, value: h });
            }
            if !step.curvature.is_finite() {
                return Err(DataError::NonFiniteCurvature {
                    k,
                    value: step.curvature,
                });
            }
        }
        self.weights.validate()?;
        self.footprint.validate()?;
        let m = self.directional_margin_mps;
        if !(m.is_finite() && m >= 0.0) {
            return Err(DataError::InvalidDirectionalMargin { value: m });
        }
        let w = self.directional_deficit_weight;
        if !(w.is_finite() && w >= 0.0) {
            return Err(DataError::InvalidDeficitWeight { value: w });
        }
        if let CorridorConstraint::Soft { penalty } = self.corridor {
            if !(penalty.is_finite() && penalty > 0.0) {
                return Err(DataError::InvalidCorridorPenalty { penalty });
            }
        }
        if let Some(w) = &self.initial_guess {
            validate_guess(w, n_variables)?;
        }
        Ok(())
    }
}

pub(crate) fn validate_guess(w: &[f64], n: usize) -> Result<(), DataError> {
    if w.len() != n {
        return Err(DataError::GuessLength {
            expected: n,
            found: w.len(),
        });
    }
    if let Some((index, &value)) = w.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(DataError::NonFiniteGuess { index, value });
    }
    Ok(())
}

/// Problem data that cannot be transcribed. Each variant names the step `k` (1-based) and
/// the value where one applies.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum DataError {
    /// A value from higher-level software: state, corridor sample, desired speed or
    /// constraint expression (with its step and index).
    #[error(transparent)]
    Api(#[from] ApiError),
    /// The horizon has no steps.
    #[error("the horizon has no steps (N = 0)")]
    EmptyHorizon,
    /// `dt` is not finite and positive.
    #[error("time step dt = {dt} s is not finite and positive")]
    InvalidTimeStep {
        /// The offending value, s.
        dt: f64,
    },
    /// An interval of an explicit time grid is not finite and positive.
    #[error("time grid interval of stage {k} = {value} s is not finite and positive")]
    InvalidInterval {
        /// Stage `k = 0..N-1`.
        k: usize,
        /// The offending value, s.
        value: f64,
    },
    /// An explicit time grid does not have one interval per stage.
    #[error("time grid has {found} intervals, the horizon has {expected} stages")]
    IntervalCount {
        /// Horizon `N`.
        expected: usize,
        /// Number of intervals given.
        found: usize,
    },
    /// A cost weight is negative or not finite.
    #[error("cost weight `{name}` = {value} is not finite and non-negative")]
    InvalidWeight {
        /// The weight's field name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The previous control holds NaN or infinity.
    #[error("previous control `{field}` is not finite ({value})")]
    NonFinitePreviousControl {
        /// `accel` or `steer`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A desired heading is NaN or infinite.
    #[error("desired heading at step {k} is not finite ({value})")]
    NonFiniteDesiredHeading {
        /// Horizon step.
        k: usize,
        /// The offending value, rad.
        value: f64,
    },
    /// The directional speed term's margin is negative, NaN or infinite.
    #[error("directional margin must be finite and >= 0 m/s, got {value}")]
    InvalidDirectionalMargin {
        /// The offending value, m/s.
        value: f64,
    },
    /// The directional speed term's progress-deficit weight is negative, NaN or infinite.
    #[error("directional deficit weight must be finite and >= 0, got {value}")]
    InvalidDeficitWeight {
        /// The offending value (dimensionless).
        value: f64,
    },
    /// A centre-line curvature is NaN or infinite.
    #[error("centre-line curvature at step {k} is not finite ({value})")]
    NonFiniteCurvature {
        /// Horizon step.
        k: usize,
        /// The offending value, 1/m.
        value: f64,
    },
    /// The initial model state has the wrong length.
    #[error("initial model state has {found} entries, the model has {expected} states")]
    InitialModelStateLength {
        /// Number of model states `nx`.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The initial model state holds NaN or infinity.
    #[error("initial model state entry {index} is not finite ({value})")]
    NonFiniteInitialModelState {
        /// Index in the model state.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A dimension of the corridor footprint is not finite and positive.
    #[error("corridor footprint `{name}` = {value} m is not finite and positive")]
    InvalidFootprint {
        /// The field name (`front_m`, `rear_m`, `half_width_m`).
        name: &'static str,
        /// The offending value, m.
        value: f64,
    },
    /// A step has body-station corridor samples but the footprint is the reference point.
    #[error(
        "step {k} has a body corridor (`body_corridor`) but the footprint is the reference point"
    )]
    BodyCorridorWithoutBody {
        /// The step, 1-based.
        k: usize,
    },
    /// The soft corridor's penalty is not finite and positive.
    #[error("soft-corridor penalty {penalty} is not finite and positive")]
    InvalidCorridorPenalty {
        /// The offending value.
        penalty: f64,
    },
    /// The initial guess has the wrong length.
    #[error("initial guess has {found} entries, the problem has {expected} variables")]
    GuessLength {
        /// Number of variables `n`.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The initial guess holds NaN or infinity.
    #[error("initial guess entry {index} is not finite ({value})")]
    NonFiniteGuess {
        /// Index in `w`.
        index: usize,
        /// The offending value.
        value: f64,
    },
}
