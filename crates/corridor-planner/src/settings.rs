//! Planner settings, formulations and driving modes.

use crate::longitudinal::ReferenceSpeedSettings;
use crate::settings_error::{AllowedRange, SettingsError};
use corridor_mpc::{CorridorConstraint, CostWeights, SpeedTerm, PAPER_DT, PAPER_HORIZON};
use std::time::Duration;

/// The default soft-corridor penalty `rho`, cost per metre of slack per step (see
/// [`PlannerSettings::corridor`]).
pub const DEFAULT_CORRIDOR_PENALTY: f64 = 1e4;

/// Which MPC formulation the planner solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Formulation {
    /// The paper's section V literally: speed term `(v_k - v_des,k)²`, the first control free
    /// of the previously applied one, one start (the previous solution shifted).
    Paper,
    /// The paper's problem with its closed-loop weaknesses fixed:
    /// - the jerk and steering-change terms also penalise the change from the control applied
    ///   in the previous period to `u_0`, so applied controls do not jump when the plan changes;
    /// - the speed term tracks the longitudinal stage's reference speed
    ///   ([`PlannerSettings::reference_speed`], `docs/formulation.md`) instead of the raw
    ///   desired speed: the fastest speed a careful driver can drive along the corridor within
    ///   the constraints and the vehicle's limits, so lateral motion has no speed deficit to
    ///   buy back; it is [`SpeedTerm::Directional`] on the velocity the model's dynamics give
    ///   (direction of travel, not yaw), the desired direction at step `k` being the corridor
    ///   heading turned towards the centre line, `psi_c,k - atan(e_k / L_k)` (`e_k` the guessed
    ///   lateral offset, `L_k` three seconds of travel, at least 5 m; see
    ///   [`PlannerSettings::lane_return_time_s`]);
    /// - with a nonconvex keep-out constraint near the plan, it also solves from guesses pushed
    ///   to the left and to the right of each obstacle and keeps the best solution (escapes the
    ///   "stop in front of the obstacle" local minimum of a warm start).
    #[default]
    Default,
}

impl Formulation {
    /// `"paper"` or `"default"`.
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Default => "default",
        }
    }

    /// The formulation called `name` (`paper` or `default`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Formulation::Paper),
            "default" => Some(Formulation::Default),
            _ => None,
        }
    }

    /// The speed term this formulation uses.
    pub fn speed_term(self) -> SpeedTerm {
        match self {
            Formulation::Paper => SpeedTerm::Paper,
            Formulation::Default => SpeedTerm::Directional,
        }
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
/// assert_eq!(s.horizon, 30);
/// assert_eq!(s.weights.jerk, 100.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// Horizon length `N`, steps (paper: 30).
    pub horizon: usize,
    /// Time between horizon steps, and the control period, s (paper: 0.075).
    pub dt: f64,
    /// Cost weights (paper's weighting with comfort weight `a = 1` by default).
    pub weights: CostWeights,
    /// The formulation ([`Formulation::Default`] by default).
    pub formulation: Formulation,
    /// Margin added to a keep-out radius when pushing a start guess around it, m.
    pub multi_start_margin_m: f64,
    /// Largest constraint violation (m, m/s, …) a solution may have to be applied; a solver
    /// "success" beyond it is treated as a failure.
    pub feasibility_tolerance: f64,
    /// Cruise speed of the cold-start guess when both the vehicle and the desired speed are
    /// at rest, m/s (the guess only; the solver decides the speed).
    pub cold_start_min_speed_mps: f64,
    /// Default formulation only: when set, the desired velocity direction at step `k` is the
    /// corridor heading turned towards the centre line, `psi_c,k - atan(e_k / L_k)`, with `e_k`
    /// the guessed lateral offset and `L_k` this many seconds of travel (at least 5 m), s
    /// (default 3 s). `None`: the corridor heading (the car then holds any lateral offset).
    pub lane_return_time_s: Option<f64>,
    /// Default formulation only: hard corridor rows, or soft ones with an exact L1 penalty
    /// (see [`CorridorConstraint`]; default `Hard`; opt in with `Soft { penalty: DEFAULT_CORRIDOR_PENALTY }`).
    /// The paper formulation always uses hard rows (section V literally).
    pub corridor: CorridorConstraint,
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
    /// 0.75 m at 10 m/s). **On by default.** Measured on the DLC closed loop
    /// (`corridor bench --repeats 2`, two rounds, 320 warm steps each; `docs/architecture.md`,
    /// "Per-step speed: where full SQP's time goes, and what was tried"): Ipopt 2.23 instead
    /// of 2.43 iterations per step and 1.68–1.74 instead of 2.18–2.26 ms; full SQP (with its
    /// `qp_tolerance_max` of 1e-9) 2.21 instead of 2.60 iterations and 0.53 instead of 0.70 ms.
    /// Off, the paper formulation's longitudinal jerk in the DLC sweep is larger
    /// (9.5e-3 against 1.7e-4 m/s³ at a = 0.01): both are solver-level noise.
    pub rolled_out_warm_start: bool,
    /// Default formulation only: the longitudinal stage ([`crate::longitudinal`]). With it
    /// (the default), the NLP's speed term tracks the fastest speed the vehicle can drive along
    /// the corridor within the constraints and its limits, instead of the raw desired speed;
    /// `None` tracks the desired speed as the paper does.
    pub reference_speed: Option<ReferenceSpeedSettings>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            horizon: PAPER_HORIZON,
            dt: PAPER_DT,
            weights: CostWeights::paper(1.0),
            formulation: Formulation::Default,
            multi_start_margin_m: 0.75,
            feasibility_tolerance: 1e-4,
            cold_start_min_speed_mps: 0.0,
            lane_return_time_s: Some(3.0),
            corridor: CorridorConstraint::Hard,
            deadline: Deadline::ControlPeriod,
            rolled_out_warm_start: true,
            reference_speed: Some(ReferenceSpeedSettings::default()),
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

    /// Hard or soft corridor rows (default formulation; see [`PlannerSettings::corridor`]).
    pub fn with_corridor(mut self, corridor: CorridorConstraint) -> Self {
        self.corridor = corridor;
        self
    }

    /// The corridor rows the planner transcribes: [`PlannerSettings::corridor`] for the
    /// default formulation, always hard for the paper's.
    pub fn effective_corridor(&self) -> CorridorConstraint {
        match self.formulation {
            Formulation::Paper => CorridorConstraint::Hard,
            Formulation::Default => self.corridor,
        }
    }

    /// Horizon length `N` and step `dt` (s).
    pub fn with_horizon(mut self, horizon: usize, dt: f64) -> Self {
        self.horizon = horizon;
        self.dt = dt;
        self
    }

    /// The per-step wall-clock budget (see [`PlannerSettings::deadline`]).
    pub fn with_deadline(mut self, deadline: Deadline) -> Self {
        self.deadline = deadline;
        self
    }

    /// The step's wall-clock budget, `None` without one.
    pub fn step_budget(&self) -> Option<Duration> {
        match self.deadline {
            Deadline::ControlPeriod => Duration::try_from_secs_f64(self.dt).ok(),
            Deadline::Budget(d) => Some(d),
            Deadline::Off => None,
        }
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
        let horizons = AllowedRange::Count {
            min: 1,
            max: 10_000,
        };
        horizons.check("horizon", self.horizon as f64)?;
        Positive.check("dt", self.dt)?;
        for (name, v) in [
            ("multi_start_margin_m", self.multi_start_margin_m),
            ("feasibility_tolerance", self.feasibility_tolerance),
            ("cold_start_min_speed_mps", self.cold_start_min_speed_mps),
        ] {
            NonNegative.check(name, v)?;
        }
        if let Some(t) = self.lane_return_time_s {
            Positive.check("lane_return_time_s", t)?;
        }
        if let CorridorConstraint::Soft { penalty } = self.corridor {
            Positive.check("corridor.penalty", penalty)?;
        }
        if let Some(r) = self.reference_speed {
            Positive.check("reference_speed.comfort_decel_mps2", r.comfort_decel_mps2)?;
            Positive.check("reference_speed.comfort_jerk_mps3", r.comfort_jerk_mps3)?;
            if let Some(d) = r.lead_decel_mps2 {
                Positive.check("reference_speed.lead_decel_mps2", d)?;
            }
            NonNegative.check("reference_speed.cap_margin_m", r.cap_margin_m)?;
        }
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
