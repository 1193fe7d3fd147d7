//! Planner settings, formulations and driving modes.

use crate::footprint::Footprint;
use crate::horizon::Horizon;
use crate::longitudinal::ReferenceSpeedSettings;
use crate::settings_error::{AllowedRange, SettingsError};
use corridor_mpc::{CorridorConstraint, CostWeights, SpeedTerm};
use std::time::Duration;

/// The default soft-corridor penalty `rho`, cost per metre of slack per step (see
/// [`CarefulOptions::corridor`]).
pub const DEFAULT_CORRIDOR_PENALTY: f64 = 1e4;

/// Which MPC formulation the planner solves, with the options of that formulation.
///
/// ```
/// use corridor_planner::{CarefulOptions, Formulation, PlannerSettings};
/// let paper = PlannerSettings::default().with_formulation(Formulation::Paper);
/// assert_eq!(paper.formulation.name(), "paper");
/// // The careful formulation without its longitudinal stage:
/// let raw = Formulation::Careful(CarefulOptions { reference_speed: None, ..Default::default() });
/// assert_eq!(raw.name(), "default");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Formulation {
    /// The paper's section V literally: speed term `(v_k - v_des,k)²`, hard corridor rows, the
    /// first control free of the previously applied one, one start (the previous solution
    /// shifted). For reproducing the paper; it has no options.
    Paper,
    /// The paper's problem with its closed-loop weaknesses fixed, as a careful driver would
    /// want it (named `default` on the command line and in reports, being the formulation a
    /// planner uses unless told otherwise; `docs/formulation.md`):
    /// - the jerk and steering-change terms also penalise the change from the control applied
    ///   in the previous period to `u_0`, so applied controls do not jump when the plan changes;
    /// - the speed term tracks the longitudinal stage's reference speed
    ///   ([`CarefulOptions::reference_speed`]) instead of the raw desired speed: the fastest
    ///   speed a careful driver can drive along the corridor within the constraints and the
    ///   vehicle's limits, so lateral motion has no speed deficit to buy back; it is
    ///   [`SpeedTerm::Directional`] on the velocity the model's dynamics give, towards the
    ///   corridor heading turned to the centre line ([`CarefulOptions::lane_return_time_s`]);
    /// - with a nonconvex keep-out constraint near the plan, it also solves from guesses pushed
    ///   to the left and to the right of each obstacle and keeps the best solution (escapes the
    ///   "stop in front of the obstacle" local minimum of a warm start).
    Careful(CarefulOptions),
}

impl Default for Formulation {
    /// [`Formulation::Careful`] with its default options.
    fn default() -> Self {
        Formulation::Careful(CarefulOptions::default())
    }
}

/// The names [`Formulation::from_name`] accepts.
pub const FORMULATION_NAMES: [&str; 2] = ["paper", "default"];

impl Formulation {
    /// `"paper"` or `"default"` (the careful formulation).
    pub fn name(&self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Careful(_) => "default",
        }
    }

    /// The formulation called `name` ([`FORMULATION_NAMES`]), with default options.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Formulation::Paper),
            "default" => Some(Formulation::default()),
            _ => None,
        }
    }

    /// The careful formulation's options, `None` for the paper's.
    pub fn careful(&self) -> Option<&CarefulOptions> {
        match self {
            Formulation::Paper => None,
            Formulation::Careful(options) => Some(options),
        }
    }

    /// The speed term this formulation uses.
    pub fn speed_term(&self) -> SpeedTerm {
        match self {
            Formulation::Paper => SpeedTerm::Paper,
            Formulation::Careful(_) => SpeedTerm::Directional,
        }
    }

    /// The corridor rows this formulation transcribes: always hard for the paper's.
    pub fn corridor(&self) -> CorridorConstraint {
        match self {
            Formulation::Paper => CorridorConstraint::Hard,
            Formulation::Careful(options) => options.corridor,
        }
    }

    /// Checks the options.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first bad option (as `formulation.OPTION`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        match self {
            Formulation::Paper => Ok(()),
            Formulation::Careful(options) => options.validate(),
        }
    }
}

/// The options of [`Formulation::Careful`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarefulOptions {
    /// The longitudinal stage ([`crate::longitudinal`]). With it (the default), the speed term
    /// tracks the fastest speed the vehicle can drive along the corridor within the
    /// constraints and its limits, instead of the raw desired speed; `None` tracks the
    /// desired speed as the paper does.
    pub reference_speed: Option<ReferenceSpeedSettings>,
    /// When set, the desired velocity direction at step `k` is the corridor heading turned
    /// towards the centre line, `psi_c,k - atan(e_k / L_k)`, with `e_k` the guessed lateral
    /// offset and `L_k` this many seconds of travel (at least 5 m), s (default 3 s). `None`:
    /// the corridor heading (the car then holds any lateral offset).
    pub lane_return_time_s: Option<f64>,
    /// Hard corridor rows, or soft ones with an exact L1 penalty (see [`CorridorConstraint`];
    /// default `Hard`; opt in with `Soft { penalty: DEFAULT_CORRIDOR_PENALTY }`).
    pub corridor: CorridorConstraint,
    /// Margin added to a keep-out radius when pushing a multi-start guess around it, m
    /// (default 0.75: the guess clears the circle by about a car's half width).
    pub multi_start_margin_m: f64,
}

impl Default for CarefulOptions {
    fn default() -> Self {
        Self {
            reference_speed: Some(ReferenceSpeedSettings::default()),
            lane_return_time_s: Some(3.0),
            corridor: CorridorConstraint::Hard,
            multi_start_margin_m: 0.75,
        }
    }
}

impl CarefulOptions {
    /// Hard or soft corridor rows (see [`CarefulOptions::corridor`]).
    pub fn with_corridor(mut self, corridor: CorridorConstraint) -> Self {
        self.corridor = corridor;
        self
    }

    /// Checks the options.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first bad option (as `formulation.OPTION`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        use AllowedRange::{NonNegative, Positive};
        NonNegative.check(
            "formulation.multi_start_margin_m",
            self.multi_start_margin_m,
        )?;
        if let Some(t) = self.lane_return_time_s {
            Positive.check("formulation.lane_return_time_s", t)?;
        }
        if let CorridorConstraint::Soft { penalty } = self.corridor {
            Positive.check("formulation.corridor.penalty", penalty)?;
        }
        if let Some(r) = self.reference_speed {
            r.validate()?;
        }
        Ok(())
    }
}

/// How long one planner step may take on the wall clock ([`PlannerSettings::deadline`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Deadline {
    /// The control period [`PlannerSettings::dt`] (the default): a closed-loop planner must
    /// hand over its plan before the next period starts.
    #[default]
    ControlPeriod,
    /// A budget of its own (> 0), e.g. the period less the time the rest of the stack needs.
    Budget(Duration),
    /// No budget: every step runs to its solver's own end, so a run depends on its inputs
    /// alone (reproduction, campaigns, tests), not on the machine's speed.
    Off,
}

/// Named driving modes (the configurability of the paper's section II-A): each is a set of
/// cost weights; nothing else needs re-tuning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DrivingMode {
    /// Smooth controls first: the paper's weighting with comfort weight `a = 10`.
    Comfort,
    /// The paper's weighting with `a = 1`.
    Normal,
    /// Tight tracking, quick reactions: `a = 0.1`.
    Sport,
    /// Gentle acceleration and a looser hold on the desired speed: `a = 1` with the
    /// acceleration-magnitude weight ×5 and the speed weight ÷5.
    Eco,
}

impl DrivingMode {
    /// The cost weights of the mode.
    pub fn weights(self) -> CostWeights {
        match self {
            DrivingMode::Comfort => CostWeights::paper(10.0),
            DrivingMode::Normal => CostWeights::paper(1.0),
            DrivingMode::Sport => CostWeights::paper(0.1),
            DrivingMode::Eco => {
                let w = CostWeights::paper(1.0);
                CostWeights {
                    accel: 5.0 * w.accel,
                    speed: w.speed / 5.0,
                    ..w
                }
            }
        }
    }
}

/// Settings of a [`TrajectoryPlanner`](crate::TrajectoryPlanner).
///
/// ```
/// use corridor_planner::{Formulation, PlannerSettings};
/// let s = PlannerSettings::default().with_comfort_weight(10.0).with_formulation(Formulation::Paper);
/// assert_eq!(s.horizon.steps(), 30);
/// assert_eq!(s.dt(), 0.075);
/// assert_eq!(s.weights.jerk, 100.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// The horizon: its stages and their intervals, the first being the control period
    /// (paper: 30 uniform stages of 0.075 s; see [`Horizon`]).
    pub horizon: Horizon,
    /// Cost weights (paper's weighting with comfort weight `a = 1` by default).
    pub weights: CostWeights,
    /// The formulation and its options ([`Formulation::Careful`] with default options).
    pub formulation: Formulation,
    /// Largest constraint violation (m, m/s, …) a solution may have to be applied; a solver
    /// "success" beyond it is treated as a failure.
    pub feasibility_tolerance: f64,
    /// Cruise speed of the cold-start guess when both the vehicle and the desired speed are
    /// at rest, m/s (the guess only; the solver decides the speed).
    pub cold_start_min_speed_mps: f64,
    /// Wall-clock budget of one [`step`](crate::TrajectoryPlanner::step), from its call to its
    /// return (default [`Deadline::ControlPeriod`]: a plan must be ready before the next period
    /// is due). Every solve of the step gets what is left of it as its time limit
    /// ([`NlpSolver::set_time_limit`](corridor_nlp::NlpSolver::set_time_limit)); multi-start
    /// guesses are skipped once it is spent. A step whose budget runs out before a solve
    /// converges returns the fallback plan with
    /// [`FallbackReason::Solver(SolveStatus::TimeLimit)`](crate::FallbackReason::Solver) and
    /// [`Diagnostics::deadline_missed`](crate::Diagnostics::deadline_missed) set. The backends
    /// check their limit between iterations (Ipopt) or QPs (SQP), so a step can overrun the
    /// budget by about one iteration plus the fallback's rollout; see the crate docs.
    /// [`Deadline::Off`] makes a run a function of its inputs alone, whatever the machine's
    /// speed (reproduction, campaigns, tests).
    pub deadline: Deadline,
    /// Warm start: roll the shifted guess's new last state out through the model
    /// ([`corridor_mpc::MpcTranscription::shift_guess`]) instead of repeating the last state
    /// ([`corridor_mpc::Layout::shift_guess`], which violates the last dynamics row by `v dt`,
    /// 0.75 m at 10 m/s). On by default: on the double lane change it saves about 10 % of
    /// Ipopt's and 15 % of full SQP's iterations (`docs/measurements/`).
    pub rolled_out_warm_start: bool,
    /// Which part of the vehicle the corridor rows and the constraints of higher-level
    /// software keep in place (default [`Footprint::Body`]: the body outline when the vehicle
    /// has one, so scenarios give obstacles their own size; [`Footprint::ReferencePoint`]
    /// reproduces the paper, whose scenarios inflate them by the vehicle's). See
    /// [`crate::footprint`].
    pub footprint: Footprint,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            horizon: Horizon::default(),
            weights: CostWeights::paper(1.0),
            formulation: Formulation::default(),
            feasibility_tolerance: 1e-4,
            cold_start_min_speed_mps: 0.0,
            deadline: Deadline::ControlPeriod,
            rolled_out_warm_start: true,
            footprint: Footprint::Body,
        }
    }
}

impl PlannerSettings {
    /// The paper's weighting with comfort weight `a` (see [`CostWeights::paper`]).
    pub fn with_comfort_weight(mut self, a: f64) -> Self {
        self.weights = CostWeights::paper(a);
        self
    }

    /// The weights of a driving mode.
    pub fn with_mode(mut self, mode: DrivingMode) -> Self {
        self.weights = mode.weights();
        self
    }

    /// Explicit weights.
    pub fn with_weights(mut self, weights: CostWeights) -> Self {
        self.weights = weights;
        self
    }

    /// A formulation.
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// A uniform horizon: `N = horizon` stages of `dt` s ([`Horizon::Uniform`]).
    pub fn with_horizon(mut self, horizon: usize, dt: f64) -> Self {
        self.horizon = Horizon::Uniform {
            steps: horizon,
            dt_s: dt,
        };
        self
    }

    /// Any horizon, e.g. [`Horizon::Graded`].
    pub fn with_time_horizon(mut self, horizon: Horizon) -> Self {
        self.horizon = horizon;
        self
    }

    /// The control period `dt_0`, s: the horizon's first interval, and the time between
    /// planner steps.
    pub fn dt(&self) -> f64 {
        self.horizon.control_period()
    }

    /// The per-step wall-clock budget (see [`PlannerSettings::deadline`]).
    pub fn with_deadline(mut self, deadline: Deadline) -> Self {
        self.deadline = deadline;
        self
    }

    /// The step's wall-clock budget, `None` without one.
    pub fn step_budget(&self) -> Option<Duration> {
        match self.deadline {
            Deadline::ControlPeriod => Duration::try_from_secs_f64(self.dt()).ok(),
            Deadline::Budget(d) => Some(d),
            Deadline::Off => None,
        }
    }

    /// Sets [`PlannerSettings::footprint`].
    pub fn with_footprint(mut self, footprint: Footprint) -> Self {
        self.footprint = footprint;
        self
    }

    /// Sets [`PlannerSettings::rolled_out_warm_start`].
    pub fn with_rolled_out_warm_start(mut self, on: bool) -> Self {
        self.rolled_out_warm_start = on;
        self
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first bad field, its value and its allowed range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        use AllowedRange::{NonNegative, Positive};
        self.horizon.validate()?;
        for (name, v) in [
            ("feasibility_tolerance", self.feasibility_tolerance),
            ("cold_start_min_speed_mps", self.cold_start_min_speed_mps),
        ] {
            NonNegative.check(name, v)?;
        }
        self.formulation.validate()?;
        if let Deadline::Budget(d) = self.deadline {
            Positive.check("deadline", d.as_secs_f64())?;
        }
        let w = &self.weights;
        for (name, v) in [
            ("weights.accuracy", w.accuracy),
            ("weights.speed", w.speed),
            ("weights.jerk", w.jerk),
            ("weights.steering", w.steering),
            ("weights.accel", w.accel),
        ] {
            NonNegative.check(name, v)?;
        }
        Ok(())
    }
}
