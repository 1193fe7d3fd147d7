//! Robustness campaigns: many random closed-loop runs, generated feasible by construction,
//! deterministic by seed, shardable, merged exactly.
//!
//! A campaign is `(seed, runs)` plus the backend, the planner's car ([`PlannerCar`]), an
//! optional planner deadline and an optional cap on the simulated time.
//! Run `i` (`0 <= i < runs`) is generated from `(seed, i)` alone by [`generate`]: a
//! [`SplitMix64`] generator seeded with [`run_seed`]`(seed, i)` draws the road, the speeds,
//! the event (obstacles, a lead car or a stop sign), the plant mismatch and the noise level,
//! and a second stream from the same run seed draws the per-period measurement noise. So any
//! subset of runs can be computed anywhere ([`Shard`]: run `i` belongs to shard `k` of `n`
//! when `i % n == k`) and [`merge`] of all shards equals the single-process campaign exactly
//! (wall-clock times aside, which live in the `timing` fields only).
//!
//! # What a run is
//!
//! - **Road**: straight (40 %) or straight–arc–straight ([`RoadSpec::Curve`], 60 %), one
//!   constant corridor of total width `W` in 3–8 m, split 35/65 % to 65/35 % between left
//!   and right. The corridor bounds the vehicle's reference point (as the planner treats it).
//! - **Speeds**: desired speed `v_des` uniform in 2–20 m/s, constant (or the stop-sign profile);
//!   start speed `v_0 = v_des` × U(0.8, 1).
//! - **Event** (one per run): none (20 %), one or two keep-out circles (35 %), a lead car
//!   (25 %), or a stop sign with a hard stop line (20 %).
//! - **Lead cars** start at 0.3–0.8 `v_des` and follow a speed profile ([`LeadProfile`]):
//!   constant (40 %); braking to 0.2–0.7 of that speed (20 %); braking to a stop (15 %);
//!   stop-and-go, braking to a stop or to at most half the speed, waiting 1–3 s, then
//!   accelerating back to 0.8–1.2 of it (at most `v_des`) (15 %); accelerating to up to
//!   1.2 `v_des` (10 %). Changes start at 1 s to 0.6 of the run's duration; the lead brakes at
//!   1 to [`LEAD_DECEL_MAX_MPS2`] and accelerates at 0.5–2 m/s²
//!   ([`corridor_sim::scenario::LeadSpeedChange`]). The planner's constraint predicts the lead at
//!   constant speed from its position and speed at the start of each period, so a speed
//!   change reaches the plan one period late (see
//!   [`corridor_sim::scenario::ConstraintSpec::LeadVehicle`]).
//! - **Planner car** ([`CampaignConfig::planner_car`], default [`PlannerCar::default`]): the
//!   paper car's geometry (`l_f = 2.67`, `l_r = 2.10` m) and bounds with the limits of a real
//!   car on a dry road, 4 m/s² of lateral acceleration and 0.5 rad/s of steering rate (the dry
//!   sedan preset's). The paper car itself has neither, and with speeds up to 20 m/s its
//!   planner planned full steering lock at 15 m/s (~45 m/s²), far outside where a kinematic
//!   bicycle is a valid model (below about 4–5 m/s²).
//! - **Plant mismatch**: the simulated plant is a kinematic bicycle with the planner car's
//!   `l_f`, `l_r` each scaled by U(0.7, 1.3) (±30 %, as in Chebly et al.), same limits (its
//!   controls are clamped to the speed, acceleration and steering bounds).
//! - **Measurement noise**: the planner gets the true state plus independent Gaussian noise,
//!   clipped at 3 σ, with σ_pos up to 5 cm (x and y), σ_psi up to 0.5°, σ_v up to 0.1 m/s
//!   (each run draws its σ's uniformly from 0 to these).
//! - **Duration**: 8–15 s (optionally capped by [`CampaignConfig::max_duration_s`]).
//!
//! # Feasible by construction
//!
//! "Feasible" means: from the start state a trajectory exists that satisfies every constraint
//! the planner is given, with margins, using at most half the vehicle's braking
//! ([`DESIGN_DECEL_MPS2`] = 2.5 of 5 m/s²) and a lateral acceleration of at most
//! [`LATERAL_ACCEL_DESIGN_MPS2`] on the centre line. It does not mean the MPC with its 2.25 s
//! horizon is recursively feasible — that is what the campaign measures. How each part is
//! made so ([`CampaignCase::check_feasibility`] checks every item on the generated data, and a
//! test runs it over thousands of seeds):
//!
//! - **The car**: [`PlannerCar::check`] — it brakes at least [`DESIGN_MARGIN`] ×
//!   [`DESIGN_DECEL_MPS2`] (and [`LEAD_DECEL_RESERVE_MPS2`] more than any lead), its lateral
//!   limit is at least [`DESIGN_MARGIN`] × [`LATERAL_ACCEL_DESIGN_MPS2`] (the default car:
//!   4 m/s² = 2 × 2 m/s²), and it reaches 20 m/s. A campaign with a car that fails this is
//!   refused.
//! - **Curvature**: the arc radius is at least `max(v_des² / LATERAL_ACCEL_DESIGN_MPS2,
//!   MIN_RADIUS_M)`, so following the centre line at the desired speed needs at most 2 m/s²
//!   of lateral acceleration (`v² kappa <= a_lat_max / 2`), and 30 m is well above the
//!   plant's smallest turning radius (≈ 7 m with the steering limit π/4 and the longest
//!   mismatched wheelbase): the arc needs at most half the steering limit even with the
//!   longest plant. The arc joins the straight without a transition curve, so a car with a
//!   steering-rate limit cuts in by the shift of the clothoid its steering ramp drives
//!   ([`PlannerCar::arc_entry_shift_m`]); it is at most [`ARC_ENTRY_SHIFT_MAX_M`] (with 0.5
//!   rad/s: below 1 cm at every generated speed and radius).
//! - **Widths**: 3–8 m for the reference point; the start is at least [`START_EDGE_MARGIN_M`]
//!   from both edges (with noise clipped at 3 σ_pos ≤ 15 cm, the measured start is inside
//!   too), heading within ±2° of the road, on the initial straight.
//! - **Obstacles**: a physical radius 0.3–1.2 m; the keep-out radius handed to the planner
//!   adds the car's footprint radius [`CAR_RADIUS_M`] and [`KEEP_OUT_MARGIN_M`]. Each circle
//!   leaves a free band of at least [`FREE_BAND_M`] for the reference point between its
//!   keep-out edge and one corridor edge (checked geometrically, curvature included). The
//!   first one's keep-out edge is more than the stopping distance `v_0² / (2 ·
//!   DESIGN_DECEL_MPS2)` + 5 m ahead of the start; a second one is 25–45 m further on.
//!   Stopping in front of them is always possible. **Swerve room**: the road before each
//!   obstacle's keep-out edge (from the start, or from the previous obstacle's rear edge) is
//!   at least the length of a swerve from where the car was (its start offset, then the
//!   previous band's middle) to the middle of a free band, plus [`SWERVE_MARGIN_M`], at the
//!   start speed and at the desired speed ([`PlannerCar::swerve_length_m`]: two arcs at the
//!   design lateral acceleration, curvature at most [`SWERVE_CURVATURE_MAX`], plus the
//!   steering-rate ramps). The check tries every choice of band per obstacle.
//! - **Lead car**: minimum gap 6–10 m between reference points (more than
//!   [`CAR_LENGTH_M`]). Two arguments, both checked on the case's lead profile:
//!   - *From the start*: a witness follower that holds `v_0` for one period
//!     ([`REACTION_S`]), then brakes at [`DESIGN_DECEL_MPS2`] (half its limit) down to the
//!     lead's lowest speed over the run and holds it keeps at least the minimum gap + 5 m
//!     throughout ([`lead_witness_closing_m`]): the start gap is drawn as minimum gap +
//!     witness closing + [`GAP_MARGIN_M`] + U(0, 15) m.
//!   - *While following*: a speed change starts at 1 s or later and brakes at most
//!     [`LEAD_DECEL_MAX_MPS2`], at least [`LEAD_DECEL_RESERVE_MPS2`] below the car's braking
//!     limit, so a follower at the minimum gap at the lead's speed that brakes at its limit
//!     one period after the lead does closes at most [`following_closing_m`] (2.1 cm at
//!     3 m/s² against 5 m/s²), far less than the 1.2–5.2 m between the minimum gap and bumper
//!     contact. (That is no promise of no gap shortfall above 1 cm, which the campaign
//!     counts; it is one of no contact.)
//! - **Stop sign**: the desired speed falls linearly with distance over `d ≥ v_des² /
//!   DESIGN_DECEL_MPS2` before the line (the ramp then asks for at most 2.5 m/s²), and the
//!   line is at least `d` + 5 m ahead of the start (beyond the stopping distance).
//!
//! # What is counted
//!
//! Per run ([`RunResult`]) and in total ([`Totals`]): steps, planner statuses by
//! [`corridor_planner::PlanStatus::label`], fallback steps, corridor violations (> 1 cm
//! outside, [`VIOLATION_TOL_M`]), keep-out intrusions (> 1 cm into the planner's keep-out
//! circle), **collisions** (reference point closer to an obstacle's centre than its physical
//! radius + [`CAR_RADIUS_M`], i.e. the car's footprint disc touches the obstacle; or a gap to
//! the lead below [`CAR_LENGTH_M`], bumpers touching), lead-gap violations (> 1 cm below the
//! minimum gap, the lead's true position), stop-line overshoots (> 1 cm), runs that ended
//! with a planner error, and panics (each run is inside `catch_unwind`).
//!
//! # Deadlines
//!
//! By default the planner has **no deadline**, and every count above is a function of
//! `(seed, run, backend, car)` alone: shards merge to exactly the single-process report. A
//! wall-clock deadline would break that, because a deadline miss changes the run: the step
//! returns the fallback plan (the previous plan shifted, else braking; status
//! `fallback-…:timelimit`), that control is applied, and every later state, status and
//! count depends on how fast the machine was at that moment. So the deadline is opt-in
//! ([`CampaignConfig::deadline_ms`], `--deadline-ms`): then the planner has that per-step
//! budget, the misses ([`corridor_planner::Diagnostics::deadline_missed`]) and their step
//! indices are in the `timing` parts of the report, and the report says its counts are not
//! reproducible. Without a deadline, `timing.steps_over_period` counts the steps whose
//! planner wall time exceeded the control period `dt` — the steps a deadline of `dt` would
//! have cut short — without changing the run.

use corridor_api::State;
use corridor_backends::Backend;
use corridor_models::{ConfigError, KinematicBicycle, Limits, Plant};
use corridor_nlp::NlpSolver;
use corridor_planner::{Deadline, PlannerSettings, TrajectoryPlanner};
use corridor_sim::closed_loop::{ClosedLoop, Observer, Period, Sensor, PLANT_SUBSTEPS};
use corridor_sim::output::RunRecord;
use corridor_sim::plot::{Chart, PlotError, Series};
use corridor_sim::scenario::{
    lead_motion, Circle, ConstraintSpec, InitialState, LeadSpeedChange, ObstacleSizes, RoadSpec,
    Scenario, ScenarioError, SpeedSpec, World,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Version of the generator: campaigns with different versions are different campaigns
/// ([`merge`] refuses to combine them).
pub const GENERATOR_VERSION: u32 = 2;
/// Lateral acceleration the curvature bound allows at the desired speed, m/s².
pub const LATERAL_ACCEL_DESIGN_MPS2: f64 = 2.0;
/// Smallest arc radius, m.
pub const MIN_RADIUS_M: f64 = 30.0;
/// Deceleration every "can stop in time" argument of the generator assumes, m/s² (half the
/// paper car's braking limit of 5 m/s²).
pub const DESIGN_DECEL_MPS2: f64 = 2.5;
/// Footprint radius of the car around its reference point for obstacles, m (half width
/// 0.9 m + 0.1 m).
pub const CAR_RADIUS_M: f64 = 1.0;
/// The paper car's front overhang, m (its body's `front_m`): the lead's gap is kept from the
/// front bumper ([`corridor_planner::Footprint::Body`]), so a lead case starts that much further.
pub const CAR_FRONT_M: f64 = 3.57;
/// Margin the keep-out radius adds beyond the car's footprint and the obstacle, m.
pub const KEEP_OUT_MARGIN_M: f64 = 0.25;
/// Smallest free band (reference point) beside every obstacle's keep-out circle, m.
pub const FREE_BAND_M: f64 = 1.0;
/// Car length: two reference points closer than this along the road are a collision, m.
pub const CAR_LENGTH_M: f64 = 4.8;
/// Smallest distance of the start from either corridor edge, m.
pub const START_EDGE_MARGIN_M: f64 = 0.75;
/// A violation counts when it exceeds this, m.
pub const VIOLATION_TOL_M: f64 = 0.01;
/// Largest relative change of the plant's `l_f`, `l_r` from the planner's.
pub const MISMATCH_MAX: f64 = 0.3;
/// Largest σ of the position noise, m.
pub const NOISE_POS_MAX_M: f64 = 0.05;
/// Largest σ of the heading noise, rad (0.5°).
pub const NOISE_HEADING_MAX_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Largest σ of the speed noise, m/s.
pub const NOISE_SPEED_MAX_MPS: f64 = 0.1;
/// How many worst cases the report lists.
pub const WORST_LISTED: usize = 10;
/// Margin factor of the generator's design values over the planner car's limits: the car
/// must brake at least this × [`DESIGN_DECEL_MPS2`] and turn at least this ×
/// [`LATERAL_ACCEL_DESIGN_MPS2`] ([`PlannerCar::check`]).
pub const DESIGN_MARGIN: f64 = 2.0;
/// Reaction time of the "can still keep the gap" arguments: one control period of the
/// paper's planner (0.075 s), the delay before a lead's speed change reaches the plan.
pub const REACTION_S: f64 = 0.075;
/// Strongest deceleration of a lead car, m/s².
pub const LEAD_DECEL_MAX_MPS2: f64 = 3.0;
/// How much harder than any lead the planner car must be able to brake, m/s².
pub const LEAD_DECEL_RESERVE_MPS2: f64 = 2.0;
/// Margin every "keeps the gap" argument adds to the minimum gap, m.
pub const GAP_MARGIN_M: f64 = 5.0;
/// Margin the obstacles' swerve room adds to the swerve's length, m.
pub const SWERVE_MARGIN_M: f64 = 5.0;
/// Largest path curvature a swerve may use, 1/m (radius 15 m, about twice the plant's
/// smallest turning radius with the longest mismatched wheelbase).
pub const SWERVE_CURVATURE_MAX: f64 = 1.0 / 15.0;
/// Largest lateral shift of the path a steering-rate-limited entry into an arc may cause, m.
pub const ARC_ENTRY_SHIFT_MAX_M: f64 = 0.1;
/// Cap on the step indices listed per run in [`RunTiming::deadline_miss_steps`].
pub const DEADLINE_STEPS_LISTED: usize = 50;

/// The planner's car in a campaign: a kinematic bicycle (`l_f`, `l_r`) with the limits the
/// planner plans for. The plant drives the same limits with its mismatched geometry.
///
/// The default is the paper car's geometry (`l_f` = 2.67 m, `l_r` = 2.10 m) and speed,
/// acceleration and steering-angle bounds, with the two limits of a real car on a dry road
/// that the paper states none of: the dry sedan preset's lateral acceleration of 4 m/s²
/// (comfort limit for automated driving, within `0.5 mu g` = 4.4 m/s² at `mu` = 0.9) and
/// front-wheel steering rate of 0.5 rad/s. Without them the planner plans what a kinematic
/// bicycle allows — full steering lock at 15 m/s, ~45 m/s² — far outside the model's
/// validity (a kinematic bicycle is a fair model below about 4–5 m/s²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerCar {
    /// Centre of mass to front axle, m.
    pub l_f_m: f64,
    /// Centre of mass to rear axle, m.
    pub l_r_m: f64,
    /// The limits (the plant is clamped to the same speed, acceleration and steering bounds).
    pub limits: Limits,
}

impl Default for PlannerCar {
    fn default() -> Self {
        let paper = KinematicBicycle::paper();
        Self {
            l_f_m: paper.l_f(),
            l_r_m: paper.l_r(),
            limits: Limits {
                lateral_accel_max_mps2: Some(4.0),
                steer_rate_max_radps: Some(0.5),
                ..Limits::PAPER
            },
        }
    }
}

impl PlannerCar {
    /// The paper car as section V states it (no lateral or steering-rate limit), for
    /// comparison with campaigns before generator version 2.
    pub fn paper() -> Self {
        Self {
            limits: Limits::PAPER,
            ..Self::default()
        }
    }

    /// The named cars (`--planner-car NAME`): `dry` ([`PlannerCar::default`]) and `paper`
    /// ([`PlannerCar::paper`]).
    pub const NAMES: [&'static str; 2] = ["dry", "paper"];

    /// The car called `name` (see [`PlannerCar::NAMES`]).
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "dry" => Some(Self::default()),
            "paper" => Some(Self::paper()),
            _ => None,
        }
    }

    /// The name of this car, if it is one of [`PlannerCar::NAMES`].
    pub fn name(&self) -> Option<&'static str> {
        Self::NAMES
            .into_iter()
            .find(|n| Self::named(n).as_ref() == Some(self))
    }

    /// The planner's model.
    ///
    /// # Errors
    /// [`ConfigError`] for unusable geometry or limits.
    pub fn model(&self) -> Result<KinematicBicycle, ConfigError> {
        KinematicBicycle::new(self.l_f_m, self.l_r_m, self.limits)
    }

    /// Wheelbase `l_f + l_r`, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.l_f_m + self.l_r_m
    }

    /// Strongest braking, m/s² (positive).
    pub fn braking_mps2(&self) -> f64 {
        -self.limits.accel_min_mps2
    }

    /// Whether the generator's arguments hold for this car: it brakes at least
    /// [`DESIGN_MARGIN`] × [`DESIGN_DECEL_MPS2`] and [`LEAD_DECEL_RESERVE_MPS2`] harder than
    /// [`LEAD_DECEL_MAX_MPS2`], its lateral limit (if any) is at least [`DESIGN_MARGIN`] ×
    /// [`LATERAL_ACCEL_DESIGN_MPS2`], it reaches 20 m/s, and its model accepts the values.
    ///
    /// # Errors
    /// [`CampaignError::Invalid`] naming the value.
    pub fn check(&self) -> Result<(), CampaignError> {
        let bad = |what: String| Err(CampaignError::Invalid(format!("planner car: {what}")));
        if let Err(e) = self.model() {
            return bad(e.to_string());
        }
        let braking = self.braking_mps2();
        if braking < DESIGN_MARGIN * DESIGN_DECEL_MPS2 {
            return bad(format!(
                "brakes at {braking} m/s², the generator needs {}",
                DESIGN_MARGIN * DESIGN_DECEL_MPS2
            ));
        }
        if braking < LEAD_DECEL_MAX_MPS2 + LEAD_DECEL_RESERVE_MPS2 {
            return bad(format!(
                "brakes at {braking} m/s², leads brake at up to {LEAD_DECEL_MAX_MPS2} + reserve {LEAD_DECEL_RESERVE_MPS2}"
            ));
        }
        if let Some(a) = self.limits.lateral_accel_limit() {
            if a < DESIGN_MARGIN * LATERAL_ACCEL_DESIGN_MPS2 {
                return bad(format!(
                    "lateral limit {a} m/s², the generator needs {}",
                    DESIGN_MARGIN * LATERAL_ACCEL_DESIGN_MPS2
                ));
            }
        }
        if self.limits.speed_max_mps < 20.0 {
            return bad(format!(
                "speed limit {} m/s below the campaign's 20 m/s",
                self.limits.speed_max_mps
            ));
        }
        Ok(())
    }

    /// Length of road a swerve by `dy` metres sideways needs at speed `v` (m/s), m: two arcs
    /// of curvature `kappa = min(LATERAL_ACCEL_DESIGN_MPS2 / v², SWERVE_CURVATURE_MAX)`
    /// (`2 sqrt(|dy| / kappa)`), plus the travel while the steering turns through its four
    /// ramps (0 → `delta` → `-delta` → 0, `4 delta / rate`, `delta = atan(L kappa)`) when the
    /// car has a steering-rate limit.
    pub fn swerve_length_m(&self, v: f64, dy: f64) -> f64 {
        let v = v.max(0.1);
        let kappa = (LATERAL_ACCEL_DESIGN_MPS2 / (v * v)).min(SWERVE_CURVATURE_MAX);
        let arcs = 2.0 * (dy.abs() / kappa).sqrt();
        let ramps = self.limits.steer_rate_limit().map_or(0.0, |rate| {
            v * 4.0 * (self.wheelbase_m() * kappa).atan() / rate
        });
        arcs + ramps
    }

    /// Lateral shift of the path when the car enters an arc of `radius` (m) at speed `v`
    /// (m/s) with its steering-rate limit: the steering ramps to `atan(L / radius)` over
    /// `T = angle / rate`, a clothoid of length `v T`, whose shift is `(v T)² / (24 radius)`
    /// (0 without a rate limit).
    pub fn arc_entry_shift_m(&self, v: f64, radius: f64) -> f64 {
        self.limits.steer_rate_limit().map_or(0.0, |rate| {
            let length = v * (self.wheelbase_m() / radius).atan() / rate;
            length * length / (24.0 * radius)
        })
    }
}

/// How a lead car's speed changes over a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeadProfile {
    /// Constant speed.
    Constant,
    /// Brakes to a lower speed and keeps it.
    Brake,
    /// Brakes to a stop and stays.
    Stop,
    /// Brakes to a low speed or a stop, then accelerates again.
    StopAndGo,
    /// Accelerates to a higher speed.
    Accelerate,
}

/// Relative closing (m) of the "can keep the gap" witness behind a lead: the follower holds
/// `v0` for [`REACTION_S`], then brakes at [`DESIGN_DECEL_MPS2`] down to the lead's lowest
/// speed over `[0, duration]` and holds that. Returns the largest
/// `s_follower(t) - (s_lead(t) - s_lead(0))` over `[0, duration]` (sampled every 5 ms) — the
/// start gap must exceed the minimum gap by this (plus [`GAP_MARGIN_M`]) for the witness to
/// keep the minimum gap throughout.
pub fn lead_witness_closing_m(
    v0: f64,
    v_lead: f64,
    changes: &[LeadSpeedChange],
    duration: f64,
) -> f64 {
    const SAMPLE_S: f64 = 0.005;
    let samples = (duration / SAMPLE_S).ceil() as usize;
    let v_min = (0..=samples)
        .map(|j| lead_motion(0.0, v_lead, changes, j as f64 * SAMPLE_S).1)
        .fold(v_lead, f64::min);
    let follower = |t: f64| {
        if t <= REACTION_S {
            return v0 * t;
        }
        let d = v0 * REACTION_S;
        let tb = t - REACTION_S;
        let dv = (v0 - v_min).max(0.0);
        let t_brake = dv / DESIGN_DECEL_MPS2;
        if tb <= t_brake {
            d + v0 * tb - 0.5 * DESIGN_DECEL_MPS2 * tb * tb
        } else {
            d + v0 * t_brake - 0.5 * DESIGN_DECEL_MPS2 * t_brake * t_brake
                + v0.min(v_min) * (tb - t_brake)
        }
    };
    (0..=samples)
        .map(|j| {
            let t = (j as f64 * SAMPLE_S).min(duration);
            follower(t) - lead_motion(0.0, v_lead, changes, t).0
        })
        .fold(0.0, f64::max)
}

/// Closing (m) of a follower driving at the lead's speed when the lead starts braking at
/// `lead_decel` (m/s²), if the follower brakes at `braking` (m/s², > `lead_decel`) after
/// [`REACTION_S`]: `a τ² / 2` while it has not reacted, then the relative speed `a τ` decays
/// at `braking - a` (`(a τ)² / (2 (braking - a))`). An upper bound also when the lead stops
/// first (the relative speed then decays at `braking`).
pub fn following_closing_m(lead_decel: f64, braking: f64) -> f64 {
    let a = lead_decel;
    let tau = REACTION_S;
    0.5 * a * tau * tau + (a * tau).powi(2) / (2.0 * (braking - a))
}

/// SplitMix64 (Steele, Lea & Flood 2014): a 64-bit state advanced by the golden-ratio
/// increment and scrambled by two xor-shift-multiply rounds. Small, fast, and the same on
/// every platform, which is all a campaign needs from its generator.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform in `[0, 1)` (53 random bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// A standard normal sample (Box–Muller), clipped to `[-3, 3]`.
    pub fn normal_clipped(&mut self) -> f64 {
        let u1 = 1.0 - self.unit(); // (0, 1]
        let u2 = self.unit();
        ((-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()).clamp(-3.0, 3.0)
    }
}

/// SplitMix64's output function (a bijection of `u64`).
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of the campaign with seed `seed`: a hash of both, so runs are
/// independent of each other and of how the campaign is split.
pub fn run_seed(seed: u64, index: u64) -> u64 {
    mix64(mix64(seed ^ 0x636F_7272_6964_6F72).wrapping_add(mix64(index.wrapping_add(1))))
}

/// Measurement noise of one run: σ of the Gaussian noise added to the state the planner gets
/// (each component clipped at 3 σ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseSpec {
    /// σ of `x` and of `y`, m.
    pub position_m: f64,
    /// σ of `psi`, rad.
    pub heading_rad: f64,
    /// σ of `v`, m/s.
    pub speed_mps: f64,
}

/// The event of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Just the road.
    Free,
    /// One or two keep-out circles.
    Obstacles,
    /// A slower car ahead.
    Lead,
    /// A stop sign with a hard stop line.
    Stop,
}

/// One generated run: the scenario the planner sees, the plant it drives and the noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignCase {
    /// Campaign seed.
    pub seed: u64,
    /// Run index in the campaign.
    pub index: u64,
    /// What the run contains besides the road.
    pub event: EventKind,
    /// The scenario (road, desired speed, constraints, start, duration).
    pub scenario: Scenario,
    /// How the lead car's speed changes (lead runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_profile: Option<LeadProfile>,
    /// Physical radius of each obstacle, m, in the order of the keep-out constraints
    /// (the keep-out radius is this + [`CAR_RADIUS_M`] + [`KEEP_OUT_MARGIN_M`]).
    pub obstacle_radii_m: Vec<f64>,
    /// The planner's car (the plant has its limits and the geometry below).
    pub planner_car: PlannerCar,
    /// The plant's centre-of-mass-to-front-axle distance, m.
    pub plant_l_f_m: f64,
    /// The plant's centre-of-mass-to-rear-axle distance, m.
    pub plant_l_r_m: f64,
    /// Measurement noise.
    pub noise: NoiseSpec,
}

/// Generates run `index` of the campaign with seed `seed` for the planner car `car` (see
/// the [module docs](self)). The scenario does not depend on the car (only the plant's
/// geometry, scaled from the car's, does); [`CampaignCase::check_feasibility`] says whether
/// the generator's arguments hold for the car.
pub fn generate(seed: u64, index: u64, car: &PlannerCar) -> CampaignCase {
    let mut rng = SplitMix64::new(run_seed(seed, index));
    let v_des = rng.uniform(2.0, 20.0);
    let v0 = v_des * rng.uniform(0.8, 1.0);
    let duration_s = rng.uniform(8.0, 15.0);
    let width = rng.uniform(3.0, 8.0);
    let left_m = width * rng.uniform(0.35, 0.65);
    let right_m = width - left_m;
    let s0 = 5.0;
    let travel = v_des * duration_s;
    let road = if rng.chance(0.6) {
        let r_min = (v_des * v_des / LATERAL_ACCEL_DESIGN_MPS2).max(MIN_RADIUS_M);
        let radius_m = r_min * rng.uniform(1.0, 2.5);
        let sign = if rng.chance(0.5) { 1.0 } else { -1.0 };
        RoadSpec::Curve {
            straight_m: rng.uniform(s0 + 15.0, s0 + 15.0 + 0.5 * travel),
            radius_m,
            angle_deg: sign * rng.uniform(20.0, 120.0),
            left_m,
            right_m,
        }
    } else {
        RoadSpec::Straight {
            length_m: travel + 100.0,
            left_m,
            right_m,
        }
    };
    let lateral_m = rng.uniform(-right_m + START_EDGE_MARGIN_M, left_m - START_EDGE_MARGIN_M);
    let heading_deg = rng.uniform(-2.0, 2.0);
    let stopping = v0 * v0 / (2.0 * DESIGN_DECEL_MPS2);
    let pick = rng.unit();
    let event = if pick < 0.2 {
        EventKind::Free
    } else if pick < 0.55 {
        EventKind::Obstacles
    } else if pick < 0.8 {
        EventKind::Lead
    } else {
        EventKind::Stop
    };
    let mut desired_speed = SpeedSpec::Constant { speed_mps: v_des };
    let mut constraints = Vec::new();
    let mut obstacle_radii_m = Vec::new();
    let mut lead_profile = None;
    match event {
        EventKind::Free => {}
        EventKind::Obstacles => {
            let count = if rng.chance(0.4) { 2 } else { 1 };
            // Where the car comes from sideways (the start, then the previous band).
            let mut from_lateral = lateral_m;
            let mut s_from = s0;
            let mut from_slack = 0.0;
            for n in 0..count {
                // Physical radius, shrunk on narrow corridors so a free band remains.
                let r_max =
                    (width - FREE_BAND_M - CAR_RADIUS_M - KEEP_OUT_MARGIN_M - 0.3).clamp(0.3, 1.2);
                let r = rng.uniform(0.3, r_max);
                let keep_out = r + CAR_RADIUS_M + KEEP_OUT_MARGIN_M;
                // Slack for the curvature: offsets of a circle's points from a curved centre
                // line differ from the offset of its centre by up to ~keep_out² / radius.
                let slack = match road {
                    RoadSpec::Curve { radius_m, .. } => keep_out * keep_out / radius_m,
                    _ => 0.0,
                };
                let free_left = rng.chance(0.5);
                let band = FREE_BAND_M + slack;
                // Centre offsets that leave `band` on the free side; the circle may reach
                // beyond the other edge but its centre stays within the corridor.
                let lateral = if free_left {
                    let hi = left_m - keep_out - band;
                    let lo = (-right_m).min(hi);
                    rng.uniform(lo, hi)
                } else {
                    let lo = -right_m + keep_out + band;
                    let hi = left_m.max(lo);
                    rng.uniform(lo, hi)
                };
                // The middle of the free band, where the swerve aims.
                let target = if free_left {
                    0.5 * (lateral + keep_out + left_m)
                } else {
                    0.5 * (lateral - keep_out - right_m)
                };
                // Room to swerve there at the start and at the desired speed (the slacks
                // cover the curvature's error in the bands' middles).
                let dy = (target - from_lateral).abs() + slack + from_slack;
                let swerve = car
                    .swerve_length_m(v0, dy)
                    .max(car.swerve_length_m(v_des, dy));
                let spacing = if n == 0 {
                    (stopping + 5.0).max(swerve + SWERVE_MARGIN_M) + rng.uniform(0.0, 0.3 * travel)
                } else {
                    rng.uniform(25.0, 45.0).max(swerve + SWERVE_MARGIN_M)
                };
                let s_m = s_from + spacing + keep_out;
                constraints.push(ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m: lateral,
                    radius_m: r,
                    point_mass_radius_m: Some(keep_out),
                });
                obstacle_radii_m.push(r);
                s_from = s_m + keep_out;
                from_lateral = target;
                from_slack = slack;
            }
        }
        EventKind::Lead => {
            let v_lead = v_des * rng.uniform(0.3, 0.8);
            let min_gap_m = rng.uniform(6.0, 10.0);
            let pick = rng.unit();
            let t_change = rng.uniform(1.0, (0.6 * duration_s).max(1.5));
            let decel = rng.uniform(1.0, LEAD_DECEL_MAX_MPS2);
            let accel = rng.uniform(0.5, 2.0);
            let change = |start_t_s: f64, speed_mps: f64, accel_mps2: f64| LeadSpeedChange {
                start_t_s,
                speed_mps,
                accel_mps2,
            };
            let (profile, speed_changes) = if pick < 0.4 {
                (LeadProfile::Constant, Vec::new())
            } else if pick < 0.6 {
                let low = v_lead * rng.uniform(0.2, 0.7);
                (LeadProfile::Brake, vec![change(t_change, low, decel)])
            } else if pick < 0.75 {
                (LeadProfile::Stop, vec![change(t_change, 0.0, decel)])
            } else if pick < 0.9 {
                let low = if rng.chance(0.5) {
                    0.0
                } else {
                    v_lead * rng.uniform(0.0, 0.5)
                };
                let dwell = rng.uniform(1.0, 3.0);
                let again = (v_lead * rng.uniform(0.8, 1.2)).min(v_des);
                let go = t_change + (v_lead - low) / decel + dwell;
                (
                    LeadProfile::StopAndGo,
                    vec![change(t_change, low, decel), change(go, again, accel)],
                )
            } else {
                let high = v_lead + (1.2 * v_des - v_lead) * rng.uniform(0.2, 1.0);
                (LeadProfile::Accelerate, vec![change(t_change, high, accel)])
            };
            let closing = lead_witness_closing_m(v0, v_lead, &speed_changes, duration_s);
            // The gap is kept from the planner's front bumper: the start leaves room for it.
            let gap0 = min_gap_m + CAR_FRONT_M + closing + GAP_MARGIN_M + rng.uniform(0.0, 15.0);
            constraints.push(ConstraintSpec::LeadVehicle {
                start_s_m: s0 + gap0,
                speed_mps: v_lead,
                min_gap_m,
                point_mass_min_gap_m: None,
                speed_changes,
            });
            lead_profile = Some(profile);
        }
        EventKind::Stop => {
            let detect_distance_m = v_des * v_des / DESIGN_DECEL_MPS2 * rng.uniform(1.0, 1.5);
            let line_s_m = s0 + detect_distance_m.max(stopping) + 5.0 + rng.uniform(0.0, 30.0);
            desired_speed = SpeedSpec::StopSign {
                cruise_mps: v_des,
                line_s_m,
                detect_distance_m,
            };
            constraints.push(ConstraintSpec::StopLine { s_m: line_s_m });
        }
    }
    let scale = |rng: &mut SplitMix64| rng.uniform(1.0 - MISMATCH_MAX, 1.0 + MISMATCH_MAX);
    let plant_l_f_m = car.l_f_m * scale(&mut rng);
    let plant_l_r_m = car.l_r_m * scale(&mut rng);
    let noise = NoiseSpec {
        position_m: rng.uniform(0.0, NOISE_POS_MAX_M),
        heading_rad: rng.uniform(0.0, NOISE_HEADING_MAX_RAD),
        speed_mps: rng.uniform(0.0, NOISE_SPEED_MAX_MPS),
    };
    let scenario = Scenario {
        name: format!("campaign-{seed}-{index}"),
        description: format!("corridor campaign seed {seed}, run {index} ({event:?})"),
        duration_s,
        initial_state: InitialState {
            s_m: s0,
            lateral_m,
            heading_deg,
            speed_mps: v0,
        },
        road,
        desired_speed,
        constraints,
    };
    CampaignCase {
        seed,
        index,
        event,
        scenario,
        lead_profile,
        obstacle_radii_m,
        planner_car: *car,
        plant_l_f_m,
        plant_l_r_m,
        noise,
    }
}

/// A generated case breaks one of the generator's feasibility promises (a bug in the
/// generator; see the [module docs](self)).
#[derive(Debug, Error, PartialEq)]
#[error("campaign case {seed}:{index} is not feasible by construction: {what}")]
pub struct FeasibilityViolation {
    /// Campaign seed.
    pub seed: u64,
    /// Run index.
    pub index: u64,
    /// Which promise, with the numbers.
    pub what: String,
}

impl CampaignCase {
    /// The desired (cruise) speed, m/s.
    pub fn desired_speed_mps(&self) -> f64 {
        match self.scenario.desired_speed {
            SpeedSpec::Constant { speed_mps } => speed_mps,
            SpeedSpec::StopSign { cruise_mps, .. } => cruise_mps,
        }
    }

    /// Checks every feasibility promise of the [module docs](self) on this case's data,
    /// geometrically where it matters (the obstacles' free bands are measured by projecting
    /// points of each keep-out circle onto the built road).
    ///
    /// # Errors
    /// [`FeasibilityViolation`] naming the first broken promise.
    pub fn check_feasibility(&self) -> Result<(), FeasibilityViolation> {
        let fail = |what: String| {
            Err(FeasibilityViolation {
                seed: self.seed,
                index: self.index,
                what,
            })
        };
        let world = match self.scenario.world() {
            Ok(w) => w,
            Err(e) => return fail(format!("scenario invalid: {e}")),
        };
        let car = &self.planner_car;
        if let Err(e) = car.check() {
            return fail(e.to_string());
        }
        let v_des = self.desired_speed_mps();
        if !(2.0..=20.0).contains(&v_des) {
            return fail(format!("desired speed {v_des} outside 2..20 m/s"));
        }
        let i = &self.scenario.initial_state;
        let v0 = i.speed_mps;
        if !(v0 > 0.0 && v0 <= v_des) {
            return fail(format!("start speed {v0} not in (0, v_des = {v_des}]"));
        }
        let (left, right) = match self.scenario.road {
            RoadSpec::Straight {
                left_m, right_m, ..
            }
            | RoadSpec::DoubleLaneChange {
                left_m, right_m, ..
            } => (left_m, right_m),
            RoadSpec::Curve {
                straight_m,
                radius_m,
                left_m,
                right_m,
                ..
            } => {
                let bound = (v_des * v_des / LATERAL_ACCEL_DESIGN_MPS2).max(MIN_RADIUS_M);
                if radius_m < bound * (1.0 - 1e-12) {
                    return fail(format!(
                        "arc radius {radius_m:.2} m below {bound:.2} m (lateral acceleration {:.2} m/s² at {v_des:.2} m/s)",
                        v_des * v_des / radius_m
                    ));
                }
                let shift = car.arc_entry_shift_m(v_des, radius_m);
                if shift > ARC_ENTRY_SHIFT_MAX_M {
                    return fail(format!(
                        "entering the arc at {v_des:.2} m/s with the steering-rate limit shifts the path {shift:.3} m (> {ARC_ENTRY_SHIFT_MAX_M} m)"
                    ));
                }
                let steer = ((1.0 + MISMATCH_MAX) * car.wheelbase_m() / radius_m).atan();
                if steer > 0.5 * car.limits.steer_max_rad {
                    return fail(format!(
                        "the arc needs {steer:.3} rad of steering with the longest plant, over half the limit"
                    ));
                }
                if i.s_m + 10.0 > straight_m {
                    return fail(format!(
                        "start at s = {} not on the initial straight ({straight_m} m)",
                        i.s_m
                    ));
                }
                (left_m, right_m)
            }
        };
        let width = left + right;
        if !(3.0..=8.0).contains(&width) {
            return fail(format!("corridor width {width} outside 3..8 m"));
        }
        let to_edge = (left - i.lateral_m).min(right + i.lateral_m);
        if to_edge < START_EDGE_MARGIN_M - 1e-9 {
            return fail(format!(
                "start {:.3} m from a corridor edge (< {START_EDGE_MARGIN_M} m)",
                to_edge
            ));
        }
        if 3.0 * self.noise.position_m > START_EDGE_MARGIN_M {
            return fail("position noise could put the measured start outside".into());
        }
        if i.heading_deg.abs() > 2.0 {
            return fail(format!("start heading {}° off the road", i.heading_deg));
        }
        let stopping = v0 * v0 / (2.0 * DESIGN_DECEL_MPS2);
        let start = world.initial_state();
        // Per obstacle: (rear edge s, road before its front edge, swerve aims).
        let mut passes: Vec<(f64, f64, Vec<f64>)> = Vec::new();
        let obstacles = world.obstacles_sized(ObstacleSizes::PointMass);
        if obstacles.len() != self.obstacle_radii_m.len() {
            return fail("one physical radius per obstacle".into());
        }
        for (n, (o, &r)) in obstacles.iter().zip(&self.obstacle_radii_m).enumerate() {
            let keep_out = r + CAR_RADIUS_M + KEEP_OUT_MARGIN_M;
            if (o.radius - keep_out).abs() > 1e-9 {
                return fail(format!(
                    "obstacle {n}: keep-out radius is not r + car + margin"
                ));
            }
            // Along the road, the keep-out edge must be beyond the stopping distance.
            let c = world.road.project(o.x, o.y);
            let ahead = c.s - o.radius - i.s_m;
            if ahead < stopping + 5.0 - 1e-9 {
                return fail(format!(
                    "obstacle {n}: keep-out edge {ahead:.2} m ahead, stopping needs {stopping:.2} m + 5 m"
                ));
            }
            // Lateral extent of the circle relative to the corridor, from 72 boundary points.
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for j in 0..72 {
                let phi = j as f64 * std::f64::consts::PI / 36.0;
                let p = world
                    .road
                    .project(o.x + o.radius * phi.cos(), o.y + o.radius * phi.sin());
                lo = lo.min(p.lateral);
                hi = hi.max(p.lateral);
            }
            let free_left = left - hi;
            let free_right = lo + right;
            if free_left.max(free_right) < FREE_BAND_M {
                return fail(format!(
                    "obstacle {n}: free bands {free_left:.3} m (left), {free_right:.3} m (right) < {FREE_BAND_M} m"
                ));
            }
            // Where the swerve can aim (the middle of each wide enough band), and how much
            // road there is from the previous obstacle's rear edge (or the start) to this
            // one's front edge.
            let mut aims = Vec::new();
            if free_left >= FREE_BAND_M {
                aims.push(0.5 * (hi + left));
            }
            if free_right >= FREE_BAND_M {
                aims.push(0.5 * (lo - right));
            }
            let from = passes.last().map_or(i.s_m, |&(s_rear, _, _)| s_rear);
            passes.push((c.s + o.radius, c.s - o.radius - from, aims));
            let d0 = ((start.x - o.x).powi(2) + (start.y - o.y).powi(2)).sqrt();
            if d0 <= o.radius {
                return fail(format!("obstacle {n}: start inside its keep-out"));
            }
        }
        // Swerve room: some choice of band per obstacle lets the car swerve from where it
        // was (the start, then the previous band) within the road before each obstacle.
        if !passes.is_empty() {
            let v_des_start = v_des;
            let fits = |v: f64, dy: f64, room: f64| {
                car.swerve_length_m(v, dy) + SWERVE_MARGIN_M <= room + 1e-9
            };
            // Depth-first over the (at most 2 × 2) band choices.
            fn search(
                passes: &[(f64, f64, Vec<f64>)],
                from: f64,
                fits: &dyn Fn(f64, f64) -> bool,
            ) -> bool {
                match passes.split_first() {
                    None => true,
                    Some(((_, room, aims), rest)) => aims
                        .iter()
                        .any(|&aim| fits(aim - from, *room) && search(rest, aim, fits)),
                }
            }
            let ok = search(&passes, i.lateral_m, &|dy, room| {
                fits(v0, dy, room) && fits(v_des_start, dy, room)
            });
            if !ok {
                let rooms: Vec<String> = passes.iter().map(|p| format!("{:.1} m", p.1)).collect();
                return fail(format!(
                    "no swerve past the obstacles fits at {v0:.2}–{v_des:.2} m/s (road before each: {})",
                    rooms.join(", ")
                ));
            }
        }
        if let Some((lead_s, min_gap)) = world.lead_s(0.0) {
            let Some((v_lead, changes)) = self.scenario.constraints.iter().find_map(|c| match c {
                ConstraintSpec::LeadVehicle {
                    speed_mps,
                    speed_changes,
                    ..
                } => Some((*speed_mps, speed_changes.as_slice())),
                _ => None,
            }) else {
                return fail("lead vehicle without a speed".into());
            };
            if min_gap <= CAR_LENGTH_M {
                return fail(format!("minimum gap {min_gap} m not above the car length"));
            }
            let closing = lead_witness_closing_m(v0, v_lead, changes, self.scenario.duration_s);
            let gap0 = lead_s - i.s_m;
            if gap0 < min_gap + closing + GAP_MARGIN_M - 1e-9 {
                return fail(format!(
                    "start gap {gap0:.2} m < min gap {min_gap:.2} + witness closing {closing:.2} + {GAP_MARGIN_M} m"
                ));
            }
            let braking = car.braking_mps2();
            for (j, c) in changes.iter().enumerate() {
                if c.start_t_s < 1.0 - 1e-12 {
                    return fail(format!(
                        "lead speed change {j} starts at {} s, before 1 s",
                        c.start_t_s
                    ));
                }
                if c.accel_mps2 > LEAD_DECEL_MAX_MPS2 + 1e-12 {
                    return fail(format!(
                        "lead speed change {j} at {} m/s², above {LEAD_DECEL_MAX_MPS2}",
                        c.accel_mps2
                    ));
                }
                let follow = following_closing_m(c.accel_mps2, braking);
                if c.accel_mps2 > braking - LEAD_DECEL_RESERVE_MPS2 + 1e-12
                    || follow >= min_gap - CAR_LENGTH_M
                {
                    return fail(format!(
                        "lead speed change {j} at {} m/s²: a follower at the minimum gap braking at {braking} m/s² after {REACTION_S} s closes {follow:.3} m of the {:.2} m to contact",
                        c.accel_mps2,
                        min_gap - CAR_LENGTH_M
                    ));
                }
            }
        }
        if let SpeedSpec::StopSign {
            cruise_mps,
            line_s_m,
            detect_distance_m,
        } = self.scenario.desired_speed
        {
            let ramp_decel = cruise_mps * cruise_mps / detect_distance_m;
            if ramp_decel > DESIGN_DECEL_MPS2 + 1e-9 {
                return fail(format!("stop ramp asks for {ramp_decel:.2} m/s²"));
            }
            let ahead = line_s_m - i.s_m;
            if ahead < detect_distance_m.max(stopping) + 5.0 - 1e-9 {
                return fail(format!(
                    "stop line {ahead:.2} m ahead, needs {:.2} m",
                    detect_distance_m.max(stopping) + 5.0
                ));
            }
        }
        for (name, plant, planner) in [
            ("l_f", self.plant_l_f_m, car.l_f_m),
            ("l_r", self.plant_l_r_m, car.l_r_m),
        ] {
            if (plant / planner - 1.0).abs() > MISMATCH_MAX + 1e-12 {
                return fail(format!("plant {name} {plant} off by more than 30 %"));
            }
        }
        Ok(())
    }
}

/// The most runs a campaign may have. Every run's result is held in memory until the report
/// is written (about a kilobyte each, so a million is about a gigabyte) and a run takes about
/// a second of a core: a million runs is already days of work on a machine. Larger numbers
/// are typing mistakes (`--runs 18446744073709551615`), refused rather than run out of memory.
pub const MAX_RUNS: u64 = 1_000_000;

/// A campaign: what defines its runs. Two shards belong to the same campaign when these are
/// equal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignConfig {
    /// Campaign seed.
    pub seed: u64,
    /// Number of runs (indices `0..runs`).
    pub runs: u64,
    /// Planner backend (`ipopt`, `sqp`, `sqp-rti`).
    pub backend: String,
    /// Cap on each run's simulated time, s (`None`: the generated 8–15 s).
    pub max_duration_s: Option<f64>,
    /// The planner's car (default: [`PlannerCar::default`], the paper car with a dry road's
    /// lateral-acceleration and steering-rate limits).
    pub planner_car: PlannerCar,
    /// The planner's per-step wall-clock deadline, ms (`None`, the default: none). With a
    /// deadline, a step that runs out of time applies a fallback plan, so the outcome counts
    /// depend on the machine and its load, and merged shards equal a single run only without
    /// one (see the [module docs](self)).
    pub deadline_ms: Option<f64>,
    /// [`GENERATOR_VERSION`] of the generator that made the runs.
    pub generator_version: u32,
}

impl CampaignConfig {
    /// A campaign of `runs` runs from `seed` on `backend`, with the generated durations.
    pub fn new(seed: u64, runs: u64, backend: &str) -> Self {
        Self {
            seed,
            runs,
            backend: backend.to_string(),
            max_duration_s: None,
            planner_car: PlannerCar::default(),
            deadline_ms: None,
            generator_version: GENERATOR_VERSION,
        }
    }

    /// Uses `car` as the planner's car.
    pub fn with_planner_car(mut self, car: PlannerCar) -> Self {
        self.planner_car = car;
        self
    }

    /// Gives the planner a per-step deadline of `ms` milliseconds.
    pub fn with_deadline_ms(mut self, ms: f64) -> Self {
        self.deadline_ms = Some(ms);
        self
    }

    /// Caps each run's simulated time at `seconds`.
    pub fn with_max_duration(mut self, seconds: f64) -> Self {
        self.max_duration_s = Some(seconds);
        self
    }

    /// The number of runs is at least 1 and at most [`MAX_RUNS`].
    ///
    /// # Errors
    /// [`CampaignError::Invalid`] naming the limit and the value.
    pub fn check_runs(&self) -> Result<(), CampaignError> {
        if self.runs == 0 {
            return Err(CampaignError::Invalid("runs must be at least 1".into()));
        }
        if self.runs > MAX_RUNS {
            return Err(CampaignError::Invalid(format!(
                "runs is {}, over the limit of {MAX_RUNS} (MAX_RUNS)",
                self.runs
            )));
        }
        Ok(())
    }

    /// The first setting in which `other` differs from this campaign (seed, runs, backend,
    /// duration cap, planner car, deadline, generator version, in that order), or `None`
    /// when they are the same campaign.
    pub fn first_difference(&self, other: &CampaignConfig) -> Option<ConfigDifference> {
        let checks: [(&'static str, String, String); 7] = [
            ("seed", self.seed.to_string(), other.seed.to_string()),
            ("runs", self.runs.to_string(), other.runs.to_string()),
            ("backend", self.backend.clone(), other.backend.clone()),
            (
                "max_duration_s",
                format!("{:?}", self.max_duration_s),
                format!("{:?}", other.max_duration_s),
            ),
            (
                "planner_car",
                format!("{:?}", self.planner_car),
                format!("{:?}", other.planner_car),
            ),
            (
                "deadline_ms",
                format!("{:?}", self.deadline_ms),
                format!("{:?}", other.deadline_ms),
            ),
            (
                "generator_version",
                self.generator_version.to_string(),
                other.generator_version.to_string(),
            ),
        ];
        checks
            .into_iter()
            .find(|(_, left, right)| left != right)
            .map(|(what, left, right)| ConfigDifference { what, left, right })
    }

    /// The case of run `index`, with the duration cap applied.
    pub fn case(&self, index: u64) -> CampaignCase {
        let mut case = generate(self.seed, index, &self.planner_car);
        if let Some(cap) = self.max_duration_s {
            case.scenario.duration_s = case.scenario.duration_s.min(cap);
        }
        case
    }
}

/// A setting in which two campaigns differ (see [`CampaignConfig::first_difference`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigDifference {
    /// The setting's name, as in `campaign.json` (`seed`, `runs`, `backend`, …).
    pub what: &'static str,
    /// Its value in the first campaign.
    pub left: String,
    /// Its value in the other.
    pub right: String,
}

/// A deterministic slice of a campaign: run `i` belongs to shard `index` of `count` when
/// `i % count == index` (round robin, so every shard gets a similar mix). `index` counts
/// from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0 <= index < count`.
    pub index: u64,
    /// Number of shards, ≥ 1.
    pub count: u64,
}

impl Shard {
    /// Parses `K/N` (`0 <= K < N`).
    ///
    /// # Errors
    /// [`CampaignError::BadShard`] naming what is wrong.
    pub fn parse(text: &str) -> Result<Self, CampaignError> {
        let bad = |why: &str| CampaignError::BadShard(format!("`{text}`: {why}"));
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 0/4"))?;
        let index: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let count: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("K must be below N (shards count from 0)"));
        }
        Ok(Self { index, count })
    }

    /// The run indices of this shard among `runs` (none for a shard that
    /// [`Shard::check`] refuses).
    pub fn indices(&self, runs: u64) -> impl Iterator<Item = u64> + '_ {
        let step = usize::try_from(self.count).unwrap_or(usize::MAX).max(1);
        let start = if self.index < self.count {
            self.index
        } else {
            runs
        };
        (start..runs).step_by(step)
    }

    /// How many runs of `runs` this shard has.
    pub fn len(&self, runs: u64) -> u64 {
        if self.count == 0 || self.index >= runs || self.index >= self.count {
            return 0;
        }
        (runs - self.index).div_ceil(self.count)
    }

    /// Whether this shard has no runs among `runs`.
    pub fn is_empty(&self, runs: u64) -> bool {
        self.len(runs) == 0
    }

    /// The checks of [`Shard::parse`] on a shard read from a file.
    ///
    /// # Errors
    /// [`CampaignError::BadShard`].
    pub fn check(&self) -> Result<(), CampaignError> {
        if self.count == 0 || self.index >= self.count {
            return Err(CampaignError::BadShard(format!(
                "{}/{}: expected 0 <= K < N",
                self.index, self.count
            )));
        }
        Ok(())
    }
}

/// Something is wrong with a campaign's settings or with results to merge.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// `--shard` is not `K/N` with `K < N`.
    #[error("invalid shard {0}")]
    BadShard(String),
    /// The settings are unusable (names the value).
    #[error("invalid campaign: {0}")]
    Invalid(String),
    /// Results to merge come from different campaigns.
    #[error("cannot merge: {what} differs ({left} vs {right})")]
    Mismatch {
        /// Which setting (`seed`, `runs`, `backend`, …).
        what: &'static str,
        /// Its value in the first result.
        left: String,
        /// Its value in the other.
        right: String,
    },
    /// A run index appears in more than one result.
    #[error("cannot merge: run {0} appears more than once")]
    Duplicate(u64),
    /// Some runs are in no result.
    #[error("cannot merge: {count} of {runs} runs missing (first: {first})")]
    Missing {
        /// How many are missing.
        count: u64,
        /// Runs of the campaign.
        runs: u64,
        /// The first missing index.
        first: u64,
    },
    /// Nothing to merge.
    #[error("cannot merge: no results given")]
    Empty,
    /// A replay reference is not `SEED:INDEX`.
    #[error("invalid replay reference `{0}`: expected SEED:INDEX, e.g. 7:42")]
    BadReplay(String),
    /// The generated scenario could not be built (a generator bug).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// The run reached its end.
    Completed,
    /// The planner (or the setup) returned an error; the message says which.
    Error {
        /// The error.
        message: String,
    },
    /// Something panicked (caught).
    Panic {
        /// The panic message.
        message: String,
    },
}

/// Wall-clock measurements of a run (machine-dependent; ignored when comparing campaigns).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    /// Median planner time per step, ms.
    pub step_ms_median: f64,
    /// Largest planner time of a step, ms.
    pub step_ms_max: f64,
    /// Steps whose planner time exceeded the control period `dt`: the steps a deadline of
    /// `dt` would have cut short (counted with or without a deadline).
    pub steps_over_period: usize,
    /// Steps that missed the planner's deadline ([`CampaignConfig::deadline_ms`];
    /// [`corridor_planner::Diagnostics::deadline_missed`]); always 0 without one.
    pub deadline_misses: usize,
    /// The first [`DEADLINE_STEPS_LISTED`] of those steps (control-period indices).
    pub deadline_miss_steps: Vec<usize>,
    /// Wall time of the whole run, s.
    pub elapsed_s: f64,
}

/// What one run measured (everything but `timing` is deterministic for a given backend
/// build).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Run index.
    pub index: u64,
    /// Its seed ([`run_seed`]).
    pub run_seed: u64,
    /// The event.
    pub event: EventKind,
    /// How the lead car's speed changes (lead runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_profile: Option<LeadProfile>,
    /// Desired (cruise) speed, m/s.
    pub desired_speed_mps: f64,
    /// Corridor width (left + right), m.
    pub width_m: f64,
    /// Arc radius of the road, m (`None`: straight).
    pub radius_m: Option<f64>,
    /// Plant `l_f` / planner `l_f` (the campaign's [`PlannerCar`]).
    pub l_f_ratio: f64,
    /// Plant `l_r` / planner `l_r`.
    pub l_r_ratio: f64,
    /// How it ended.
    pub outcome: Outcome,
    /// Control periods simulated.
    pub steps: usize,
    /// Planner statuses by label.
    pub status_counts: BTreeMap<String, usize>,
    /// Steps that applied a fallback plan.
    pub fallbacks: usize,
    /// Largest distance of the reference point outside the corridor, m.
    pub max_corridor_violation_m: f64,
    /// Largest intrusion into any keep-out circle, m (0: none).
    pub max_keep_out_intrusion_m: f64,
    /// Largest overlap of the car's footprint with an obstacle or of the car with the lead
    /// (`CAR_LENGTH_M - gap`), m (0: no contact).
    pub max_collision_depth_m: f64,
    /// Whether the car touched an obstacle.
    pub obstacle_collision: bool,
    /// Whether the car touched the lead car.
    pub lead_collision: bool,
    /// Largest shortfall below the lead's minimum gap, m (0: none).
    pub max_gap_shortfall_m: f64,
    /// Largest distance past the stop line, m (0: none or no line).
    pub stop_overshoot_m: f64,
    /// Largest |lateral offset| from the centre line, m.
    pub max_lateral_error_m: f64,
    /// Speed at the end, m/s.
    pub final_speed_mps: f64,
    /// Wall-clock measurements.
    pub timing: RunTiming,
}

impl RunResult {
    fn blank(case: &CampaignCase) -> Self {
        let (width_m, radius_m) = match case.scenario.road {
            RoadSpec::Straight {
                left_m, right_m, ..
            }
            | RoadSpec::DoubleLaneChange {
                left_m, right_m, ..
            } => (left_m + right_m, None),
            RoadSpec::Curve {
                left_m,
                right_m,
                radius_m,
                ..
            } => (left_m + right_m, Some(radius_m)),
        };
        Self {
            index: case.index,
            run_seed: run_seed(case.seed, case.index),
            event: case.event,
            lead_profile: case.lead_profile,
            desired_speed_mps: case.desired_speed_mps(),
            width_m,
            radius_m,
            l_f_ratio: case.plant_l_f_m / case.planner_car.l_f_m,
            l_r_ratio: case.plant_l_r_m / case.planner_car.l_r_m,
            outcome: Outcome::Completed,
            steps: 0,
            status_counts: BTreeMap::new(),
            fallbacks: 0,
            max_corridor_violation_m: 0.0,
            max_keep_out_intrusion_m: 0.0,
            max_collision_depth_m: 0.0,
            obstacle_collision: false,
            lead_collision: false,
            max_gap_shortfall_m: 0.0,
            stop_overshoot_m: 0.0,
            max_lateral_error_m: 0.0,
            final_speed_mps: 0.0,
            timing: RunTiming::default(),
        }
    }

    /// Fills the measurements from a finished run and the contacts seen during it.
    fn measure(&mut self, record: &RunRecord, contacts: &Contacts) {
        let m = &record.metrics;
        self.steps = record.steps.len();
        self.status_counts = m.status_counts.clone();
        self.fallbacks = m.fallbacks;
        self.max_corridor_violation_m = m.max_corridor_violation_m;
        self.stop_overshoot_m = m.stop_overshoot_m.unwrap_or(0.0);
        self.max_lateral_error_m = m.max_lateral_error_m;
        self.final_speed_mps = m.final_speed_mps;
        self.max_keep_out_intrusion_m = contacts.max_keep_out_intrusion_m;
        self.max_collision_depth_m = contacts.max_collision_depth_m;
        self.obstacle_collision = contacts.obstacle_collision;
        self.lead_collision = contacts.lead_collision;
        self.max_gap_shortfall_m = contacts.max_gap_shortfall_m;
        let times: Vec<f64> = record.steps.iter().map(|r| r.solve_time_ms).collect();
        self.timing.step_ms_median = m.solve_time_ms.median;
        self.timing.step_ms_max = m.solve_time_ms.max;
        self.timing.steps_over_period = times.iter().filter(|&&t| t > record.dt * 1e3).count();
        let missed: Vec<usize> = record
            .steps
            .iter()
            .enumerate()
            .filter(|(_, r)| r.deadline_missed)
            .map(|(k, _)| k)
            .collect();
        self.timing.deadline_misses = missed.len();
        self.timing.deadline_miss_steps = missed.into_iter().take(DEADLINE_STEPS_LISTED).collect();
    }

    /// Whether the run reached its end.
    pub fn completed(&self) -> bool {
        self.outcome == Outcome::Completed
    }

    /// How bad the run was, for ranking: `(class, magnitude)`, larger is worse. Classes:
    /// 6 panic, 5 error, 4 collision, 3 corridor violation, 2 keep-out intrusion, gap
    /// shortfall or stop-line overshoot, 1 fallbacks, 0 clean.
    pub fn severity(&self) -> (u8, f64) {
        match &self.outcome {
            Outcome::Panic { .. } => return (6, 0.0),
            Outcome::Error { .. } => return (5, 0.0),
            Outcome::Completed => {}
        }
        if self.obstacle_collision || self.lead_collision {
            (4, self.max_collision_depth_m)
        } else if self.max_corridor_violation_m > VIOLATION_TOL_M {
            (3, self.max_corridor_violation_m)
        } else {
            let minor = self
                .max_keep_out_intrusion_m
                .max(self.max_gap_shortfall_m)
                .max(self.stop_overshoot_m);
            if minor > VIOLATION_TOL_M {
                (2, minor)
            } else if self.fallbacks > 0 {
                (1, self.fallbacks as f64)
            } else {
                (0, self.max_corridor_violation_m)
            }
        }
    }

    /// What made the run bad, in words.
    pub fn verdict(&self) -> String {
        match &self.outcome {
            Outcome::Panic { message } => return format!("panic: {message}"),
            Outcome::Error { message } => return format!("error: {message}"),
            Outcome::Completed => {}
        }
        let mut parts = Vec::new();
        if self.obstacle_collision {
            parts.push(format!(
                "obstacle collision (depth {:.3} m)",
                self.max_collision_depth_m
            ));
        }
        if self.lead_collision {
            parts.push(format!(
                "lead collision (depth {:.3} m)",
                self.max_collision_depth_m
            ));
        }
        if self.max_corridor_violation_m > VIOLATION_TOL_M {
            parts.push(format!(
                "corridor violation {:.3} m",
                self.max_corridor_violation_m
            ));
        }
        if self.max_keep_out_intrusion_m > VIOLATION_TOL_M {
            parts.push(format!(
                "keep-out intrusion {:.3} m",
                self.max_keep_out_intrusion_m
            ));
        }
        if self.max_gap_shortfall_m > VIOLATION_TOL_M {
            parts.push(format!("gap shortfall {:.3} m", self.max_gap_shortfall_m));
        }
        if self.stop_overshoot_m > VIOLATION_TOL_M {
            parts.push(format!("stop overshoot {:.3} m", self.stop_overshoot_m));
        }
        if self.fallbacks > 0 {
            parts.push(format!("{} fallback steps", self.fallbacks));
        }
        if parts.is_empty() {
            "clean".into()
        } else {
            parts.join(", ")
        }
    }
}

/// The contacts of one run with the case's obstacles and lead car, at every control instant
/// (the end of the run included). Every field starts at 0 / `false`.
#[derive(Clone, Debug, Default)]
struct Contacts {
    /// Largest intrusion into any keep-out circle, m.
    max_keep_out_intrusion_m: f64,
    /// Largest overlap of the car's footprint with an obstacle or of the car with the lead,
    /// m.
    max_collision_depth_m: f64,
    /// Whether the car touched an obstacle.
    obstacle_collision: bool,
    /// Whether the car touched the lead car.
    lead_collision: bool,
    /// Largest shortfall below the lead's minimum gap, m.
    max_gap_shortfall_m: f64,
}

/// Watches a campaign run for [`Contacts`], period by period.
struct ContactWatch<'a> {
    case: &'a CampaignCase,
    world: &'a World,
    obstacles: Vec<Circle>,
    contacts: Contacts,
    /// Time (s) and true state at the end of the last period seen.
    end: Option<(f64, State)>,
}

impl<'a> ContactWatch<'a> {
    fn new(case: &'a CampaignCase, world: &'a World) -> Self {
        Self {
            case,
            world,
            obstacles: world.obstacles_sized(ObstacleSizes::PointMass),
            contacts: Contacts::default(),
            end: None,
        }
    }

    /// Checks the car at `z` at time `t` (s).
    fn check(&mut self, t: f64, z: &State) {
        let c = &mut self.contacts;
        for (o, r) in self.obstacles.iter().zip(&self.case.obstacle_radii_m) {
            let d = ((z.x - o.x).powi(2) + (z.y - o.y).powi(2)).sqrt();
            c.max_keep_out_intrusion_m = c.max_keep_out_intrusion_m.max(o.radius - d);
            let depth = r + CAR_RADIUS_M - d;
            if depth > 0.0 {
                c.obstacle_collision = true;
                c.max_collision_depth_m = c.max_collision_depth_m.max(depth);
            }
        }
        if let Some((lead, min_gap)) = self.world.lead_s(t) {
            let gap = lead - self.world.road.project(z.x, z.y).s;
            c.max_gap_shortfall_m = c.max_gap_shortfall_m.max(min_gap - gap);
            let depth = CAR_LENGTH_M - gap;
            if depth > 0.0 {
                c.lead_collision = true;
                c.max_collision_depth_m = c.max_collision_depth_m.max(depth);
            }
        }
    }

    /// The contacts, after checking the run's end (`final_state` at time 0 for a run
    /// without periods).
    fn finish(mut self, final_state: &State) -> Contacts {
        let (t, z) = self.end.unwrap_or((0.0, *final_state));
        self.check(t, &z);
        self.contacts
    }
}

impl<const NS: usize> Observer<KinematicBicycle, NS, KinematicBicycle> for ContactWatch<'_> {
    fn period(&mut self, period: &Period<'_>, _: &TrajectoryPlanner<KinematicBicycle, NS>) {
        self.check(period.t, period.state);
        self.end = Some((period.t + period.dt, *period.next_state));
    }
}

/// Runs one case in closed loop on `backend`: a planner for the case's [`PlannerCar`]
/// (default settings and formulation, and the per-step deadline `deadline_ms` if given) with
/// the measurement noise, driving the mismatched plant. Returns the record (when the run
/// completed) and the result; a planner error or a panic is an [`Outcome`], never an `Err`
/// or an unwind.
pub fn run_case(
    case: &CampaignCase,
    backend: &str,
    deadline_ms: Option<f64>,
) -> (Option<RunRecord>, RunResult) {
    run_case_with(case, deadline_ms, &|| {
        backend
            .parse::<Backend>()
            .and_then(Backend::build)
            .map_err(|e| e.to_string())
    })
}

/// A backend for one run, or why there is none.
pub type SolverFactory<'a> = &'a dyn Fn() -> Result<Box<dyn NlpSolver + Send>, String>;

/// As [`run_case`], with the solver made by `solver` (a panic in it counts as the run's
/// panic, like any other inside the run).
pub fn run_case_with(
    case: &CampaignCase,
    deadline_ms: Option<f64>,
    solver: SolverFactory<'_>,
) -> (Option<RunRecord>, RunResult) {
    let started = Instant::now();
    let mut result = RunResult::blank(case);
    let attempt = catch_unwind(AssertUnwindSafe(
        || -> Result<(RunRecord, Contacts), String> {
            let world = case.scenario.world().map_err(|e| e.to_string())?;
            let solver = solver()?;
            // No deadline unless asked: a run is then a function of its seed alone.
            let mut settings = PlannerSettings::default().with_deadline(Deadline::Off);
            if let Some(ms) = deadline_ms {
                let budget = Duration::try_from_secs_f64(ms / 1e3)
                    .map_err(|e| format!("deadline {ms} ms: {e}"))?;
                settings = settings.with_deadline(Deadline::Budget(budget));
            }
            let car = &case.planner_car;
            let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
                car.model().map_err(|e| e.to_string())?,
                settings,
                solver,
            )
            .map_err(|e| e.to_string())?;
            let plant_model = KinematicBicycle::new(case.plant_l_f_m, case.plant_l_r_m, car.limits)
                .map_err(|e| e.to_string())?;
            let plant = Plant::new(plant_model, PLANT_SUBSTEPS).map_err(|e| e.to_string())?;
            let mut noise_rng =
                SplitMix64::new(run_seed(case.seed, case.index) ^ 0x6E6F_6973_655F_7331);
            let noise = case.noise;
            let mut measure = |_: usize, z: &State| {
                State::new(
                    z.x + noise.position_m * noise_rng.normal_clipped(),
                    z.y + noise.position_m * noise_rng.normal_clipped(),
                    z.psi + noise.heading_rad * noise_rng.normal_clipped(),
                    (z.v + noise.speed_mps * noise_rng.normal_clipped()).max(0.0),
                )
            };
            let mut watch = ContactWatch::new(case, &world);
            let record = ClosedLoop::new(&world, &mut planner, &plant)
                .with_sensor(Sensor::Measured(&mut measure))
                .recorded_as("default", 1.0)
                .run(&mut watch, &mut |_, _| {})
                .map_err(|e| e.to_string())?;
            let contacts = watch.finish(&record.final_state);
            Ok((record, contacts))
        },
    ));
    let record = match attempt {
        Ok(Ok((record, contacts))) => {
            result.measure(&record, &contacts);
            Some(record)
        }
        Ok(Err(message)) => {
            result.outcome = Outcome::Error { message };
            None
        }
        Err(payload) => {
            result.outcome = Outcome::Panic {
                message: corridor_api::panic_message(payload.as_ref()),
            };
            None
        }
    };
    result.timing.elapsed_s = started.elapsed().as_secs_f64();
    (record, result)
}

/// Totals over a campaign's runs (everything but `timing` deterministic).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Totals {
    /// Runs in the result.
    pub runs: usize,
    /// Runs that reached their end.
    pub completed: usize,
    /// Runs that ended with a planner/setup error.
    pub errors: usize,
    /// Runs that panicked (caught).
    pub panics: usize,
    /// Control periods simulated.
    pub steps: usize,
    /// Planner statuses by label, over all steps.
    pub status_counts: BTreeMap<String, usize>,
    /// Steps that applied a fallback plan.
    pub fallback_steps: usize,
    /// Runs with at least one fallback step.
    pub runs_with_fallbacks: usize,
    /// Runs with a corridor violation > 1 cm.
    pub corridor_violations: usize,
    /// Runs with a keep-out intrusion > 1 cm.
    pub keep_out_intrusions: usize,
    /// Runs where the car touched an obstacle.
    pub obstacle_collisions: usize,
    /// Runs where the car touched the lead car.
    pub lead_collisions: usize,
    /// Runs with a gap shortfall > 1 cm.
    pub gap_violations: usize,
    /// Runs with a stop-line overshoot > 1 cm.
    pub stop_overshoots: usize,
    /// Runs per event kind.
    pub events: BTreeMap<String, usize>,
    /// Lead runs per lead speed profile.
    pub lead_profiles: BTreeMap<String, usize>,
    /// Wall-clock totals.
    pub timing: TotalsTiming,
}

/// Wall-clock totals (machine-dependent).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TotalsTiming {
    /// Steps whose planner time exceeded `dt`.
    pub steps_over_period: usize,
    /// Steps that missed the planner's deadline (0 without one).
    pub deadline_misses: usize,
    /// Runs with at least one deadline miss.
    pub runs_with_deadline_misses: usize,
    /// Largest planner time of any step, ms.
    pub step_ms_max: f64,
    /// Median over runs of each run's median step time, ms.
    pub step_ms_median_of_medians: f64,
    /// Sum of the runs' wall times, s.
    pub run_seconds: f64,
}

impl Totals {
    /// Totals of `results`.
    pub fn of(results: &[RunResult]) -> Self {
        let mut t = Totals {
            runs: results.len(),
            ..Totals::default()
        };
        let mut medians = Vec::new();
        for r in results {
            match r.outcome {
                Outcome::Completed => t.completed += 1,
                Outcome::Error { .. } => t.errors += 1,
                Outcome::Panic { .. } => t.panics += 1,
            }
            *t.events.entry(label_of(&r.event)).or_default() += 1;
            t.steps += r.steps;
            for (k, v) in &r.status_counts {
                *t.status_counts.entry(k.clone()).or_default() += v;
            }
            t.fallback_steps += r.fallbacks;
            t.runs_with_fallbacks += usize::from(r.fallbacks > 0);
            t.corridor_violations += usize::from(r.max_corridor_violation_m > VIOLATION_TOL_M);
            t.keep_out_intrusions += usize::from(r.max_keep_out_intrusion_m > VIOLATION_TOL_M);
            t.obstacle_collisions += usize::from(r.obstacle_collision);
            t.lead_collisions += usize::from(r.lead_collision);
            t.gap_violations += usize::from(r.max_gap_shortfall_m > VIOLATION_TOL_M);
            t.stop_overshoots += usize::from(r.stop_overshoot_m > VIOLATION_TOL_M);
            if let Some(p) = r.lead_profile {
                *t.lead_profiles.entry(label_of(&p)).or_default() += 1;
            }
            t.timing.steps_over_period += r.timing.steps_over_period;
            t.timing.deadline_misses += r.timing.deadline_misses;
            t.timing.runs_with_deadline_misses += usize::from(r.timing.deadline_misses > 0);
            t.timing.step_ms_max = t.timing.step_ms_max.max(r.timing.step_ms_max);
            t.timing.run_seconds += r.timing.elapsed_s;
            if r.completed() {
                medians.push(r.timing.step_ms_median);
            }
        }
        t.timing.step_ms_median_of_medians = corridor_sim::metrics::TimeStats::of(&medians).median;
        t
    }
}

/// The serde name of a unit variant (`lead`, `stop_and_go`).
fn label_of<T: Serialize + std::fmt::Debug>(value: &T) -> String {
    serde_json::to_value(value).map_or_else(
        |_| format!("{value:?}"),
        |v| v.as_str().unwrap_or_default().to_string(),
    )
}

/// One of the worst runs, with what it takes to replay it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorstCase {
    /// Campaign seed.
    pub seed: u64,
    /// Run index.
    pub index: u64,
    /// Severity class (see [`RunResult::severity`]).
    pub class: u8,
    /// What went wrong.
    pub verdict: String,
    /// The command that re-runs it and writes its CSV, summary, scenario and figure.
    pub replay: String,
}

/// A campaign's (or a shard's) results: `campaign.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignReport {
    /// What defines the campaign.
    pub config: CampaignConfig,
    /// The shard these results are (`None`: the whole campaign, run at once or merged).
    pub shard: Option<Shard>,
    /// Totals over [`CampaignReport::results`].
    pub totals: Totals,
    /// The worst runs, worst first (only runs with something to report).
    pub worst: Vec<WorstCase>,
    /// One result per run, by index.
    pub results: Vec<RunResult>,
}

impl CampaignReport {
    /// A report of `results` (sorted here by index).
    pub fn new(config: CampaignConfig, shard: Option<Shard>, mut results: Vec<RunResult>) -> Self {
        results.sort_by_key(|r| r.index);
        let totals = Totals::of(&results);
        let mut ranked: Vec<&RunResult> = results.iter().filter(|r| r.severity().0 > 0).collect();
        ranked.sort_by(|a, b| {
            let (ca, ma) = a.severity();
            let (cb, mb) = b.severity();
            cb.cmp(&ca)
                .then(mb.total_cmp(&ma))
                .then(a.index.cmp(&b.index))
        });
        let worst = ranked
            .iter()
            .take(WORST_LISTED)
            .map(|r| WorstCase {
                seed: config.seed,
                index: r.index,
                class: r.severity().0,
                verdict: r.verdict(),
                replay: replay_command(&config, r.index),
            })
            .collect();
        Self {
            config,
            shard,
            totals,
            worst,
            results,
        }
    }

    /// `campaign.md`: settings, totals, statuses, worst cases.
    pub fn to_markdown(&self) -> String {
        let c = &self.config;
        let t = &self.totals;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Robustness campaign: seed {}, {} runs, backend {}\n",
            c.seed, c.runs, c.backend
        );
        if let Some(sh) = self.shard {
            let _ = writeln!(
                s,
                "Shard {}/{} ({} of the runs; combine with `corridor campaign merge`).\n",
                sh.index, sh.count, t.runs
            );
        }
        if let Some(cap) = c.max_duration_s {
            let _ = writeln!(s, "Runs capped at {cap} s of simulated time.\n");
        }
        let _ = writeln!(
            s,
            "Generator v{}: feasible by construction (see `corridor_experiments::campaign`). Counts are runs unless they say steps.\n",
            c.generator_version
        );
        let car = &c.planner_car;
        let limit = |v: Option<f64>, unit: &str| {
            v.filter(|x| x.is_finite())
                .map_or_else(|| "none".to_string(), |x| format!("{x} {unit}"))
        };
        let _ = writeln!(
            s,
            "Planner car: kinematic bicycle l_f {} m, l_r {} m; acceleration {} to {} m/s², steering ±{:.3} rad, lateral acceleration {}, steering rate {}.\n",
            car.l_f_m,
            car.l_r_m,
            car.limits.accel_min_mps2,
            car.limits.accel_max_mps2,
            car.limits.steer_max_rad,
            limit(car.limits.lateral_accel_max_mps2, "m/s²"),
            limit(car.limits.steer_rate_max_radps, "rad/s"),
        );
        match c.deadline_ms {
            Some(ms) => {
                let _ = writeln!(
                    s,
                    "Planner deadline {ms} ms per step: a step that runs out applies a fallback plan, so these counts depend on the machine's speed and load (not reproducible by seed).\n"
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "No planner deadline (deterministic by seed); the steps a deadline of dt would have cut short are the wall-clock \"steps over dt\".\n"
                );
            }
        }
        let _ = writeln!(s, "| what | count |\n|---|---|");
        let events: Vec<String> = t.events.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let profiles: Vec<String> = t
            .lead_profiles
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let deadline_misses = match c.deadline_ms {
            Some(_) => format!(
                "{} in {} runs",
                t.timing.deadline_misses, t.timing.runs_with_deadline_misses
            ),
            None => "– (no deadline; `--deadline-ms`)".to_string(),
        };
        let rows: [(&str, String); 18] = [
            ("runs", format!("{} ({})", t.runs, events.join(", "))),
            ("lead speed profiles", profiles.join(", ")),
            ("completed", t.completed.to_string()),
            ("panics", t.panics.to_string()),
            ("planner errors", t.errors.to_string()),
            ("steps", t.steps.to_string()),
            ("fallback steps", t.fallback_steps.to_string()),
            ("runs with fallbacks", t.runs_with_fallbacks.to_string()),
            (
                "corridor violations > 1 cm",
                t.corridor_violations.to_string(),
            ),
            ("obstacle collisions", t.obstacle_collisions.to_string()),
            ("lead-car collisions", t.lead_collisions.to_string()),
            (
                "keep-out intrusions > 1 cm",
                t.keep_out_intrusions.to_string(),
            ),
            ("lead-gap shortfalls > 1 cm", t.gap_violations.to_string()),
            ("stop-line overshoots > 1 cm", t.stop_overshoots.to_string()),
            ("deadline misses (steps; wall clock)", deadline_misses),
            (
                "steps over the control period dt (wall clock)",
                t.timing.steps_over_period.to_string(),
            ),
            (
                "step time, median of run medians / max (ms, wall clock)",
                format!(
                    "{:.2} / {:.2}",
                    t.timing.step_ms_median_of_medians, t.timing.step_ms_max
                ),
            ),
            (
                "run time, sum (s, wall clock)",
                format!("{:.1}", t.timing.run_seconds),
            ),
        ];
        for (k, v) in rows {
            let _ = writeln!(s, "| {k} | {v} |");
        }
        let _ = writeln!(
            s,
            "\n## Planner statuses (steps)\n\n| status | steps |\n|---|---|"
        );
        for (k, v) in &t.status_counts {
            let _ = writeln!(s, "| `{k}` | {v} |");
        }
        let _ = writeln!(s, "\n## Worst cases\n");
        if self.worst.is_empty() {
            let _ = writeln!(
                s,
                "No run had a fallback, a violation, a collision, an error or a panic."
            );
        } else {
            let _ = writeln!(s, "| run | event | v_des (m/s) | width (m) | radius (m) | l_f, l_r ratio | what | replay |\n|---|---|---|---|---|---|---|---|");
            for w in &self.worst {
                let Some(r) = self.results.iter().find(|r| r.index == w.index) else {
                    continue;
                };
                let event = match r.lead_profile {
                    Some(p) => format!("{:?} ({})", r.event, label_of(&p)),
                    None => format!("{:?}", r.event),
                };
                let _ = writeln!(
                    s,
                    "| {}:{} | {} | {:.2} | {:.2} | {} | {:.2}, {:.2} | {} | `{}` |",
                    w.seed,
                    w.index,
                    event,
                    r.desired_speed_mps,
                    r.width_m,
                    r.radius_m
                        .map_or_else(|| "–".to_string(), |v| format!("{v:.0}")),
                    r.l_f_ratio,
                    r.l_r_ratio,
                    w.verdict,
                    w.replay
                );
            }
        }
        s
    }

    /// The report as pretty JSON (`campaign.json`).
    ///
    /// # Errors
    /// The encoder's message (it cannot fail for finite data).
    pub fn to_json(&self) -> Result<String, String> {
        serde_json::to_string_pretty(self).map_err(|e| e.to_string())
    }

    /// Reads a report from `campaign.json` text.
    ///
    /// # Errors
    /// The decoder's message (with line and column).
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }
}

/// The command that replays run `index` of campaign `config`.
pub fn replay_command(config: &CampaignConfig, index: u64) -> String {
    let mut s = format!(
        "corridor campaign --replay {}:{index} --backend {}",
        config.seed, config.backend
    );
    if let Some(cap) = config.max_duration_s {
        let _ = write!(s, " --max-duration {cap}");
    }
    if let Some(ms) = config.deadline_ms {
        let _ = write!(s, " --deadline-ms {ms}");
    }
    match config.planner_car.name() {
        Some("dry") => {}
        Some(name) => {
            let _ = write!(s, " --planner-car {name}");
        }
        None => s.push_str(" (with this campaign's planner car, see campaign.json)"),
    }
    s
}

/// Parses a replay reference `SEED:INDEX`.
///
/// # Errors
/// [`CampaignError::BadReplay`].
pub fn parse_replay(text: &str) -> Result<(u64, u64), CampaignError> {
    let bad = || CampaignError::BadReplay(text.to_string());
    let (s, i) = text.split_once(':').ok_or_else(bad)?;
    Ok((
        s.trim().parse().map_err(|_| bad())?,
        i.trim().parse().map_err(|_| bad())?,
    ))
}

/// Runs the runs of `shard` (all when `None`) of campaign `config`, one after the other in
/// this process; `progress` gets `(done, total)` runs.
///
/// # Errors
/// [`CampaignError::Invalid`] for an unknown backend, no runs, or a bad duration cap.
pub fn run_campaign(
    config: &CampaignConfig,
    shard: Option<Shard>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<CampaignReport, CampaignError> {
    config.check_runs()?;
    if let Some(sh) = &shard {
        sh.check()?;
    }
    if let Some(cap) = config
        .max_duration_s
        .filter(|c| !(c.is_finite() && *c > 0.0))
    {
        return Err(CampaignError::Invalid(format!(
            "max_duration_s must be positive, got {cap}"
        )));
    }
    if let Some(ms) = config
        .deadline_ms
        .filter(|ms| !(ms.is_finite() && *ms > 0.0 && *ms <= 1e6))
    {
        return Err(CampaignError::Invalid(format!(
            "deadline_ms must be positive and at most 1e6 ms, got {ms}"
        )));
    }
    config.planner_car.check()?;
    config
        .backend
        .parse::<Backend>()
        .and_then(Backend::build)
        .map_err(|e| CampaignError::Invalid(e.to_string()))?;
    // Iterated, not collected: the indices of a large campaign are not held in memory.
    let indices: Box<dyn Iterator<Item = u64>> = match &shard {
        Some(sh) => Box::new(sh.indices(config.runs)),
        None => Box::new(0..config.runs),
    };
    let total = shard.map_or(config.runs, |sh| sh.len(config.runs));
    let total = usize::try_from(total).unwrap_or(usize::MAX);
    let mut results = Vec::new();
    for (done, index) in indices.enumerate() {
        let (_, result) = run_case(&config.case(index), &config.backend, config.deadline_ms);
        results.push(result);
        progress(done + 1, total);
    }
    Ok(CampaignReport::new(config.clone(), shard, results))
}

/// Combines shard reports of one campaign into the report of the whole campaign (equal to
/// running it in one process, wall-clock times aside).
///
/// # Errors
/// [`CampaignError::Mismatch`] when the reports are of different campaigns (seed, runs,
/// backend, duration cap or generator version), [`CampaignError::Duplicate`] when a run is in
/// two of them, [`CampaignError::Missing`] when some run is in none,
/// [`CampaignError::Empty`] for no reports.
pub fn merge(reports: Vec<CampaignReport>) -> Result<CampaignReport, CampaignError> {
    let first = reports.first().ok_or(CampaignError::Empty)?.config.clone();
    // Headers first, before anything is allocated by their numbers.
    for r in &reports {
        r.config.check_runs()?;
        if let Some(sh) = &r.shard {
            sh.check()?;
        }
        if r.results.len() as u64 > r.config.runs {
            return Err(CampaignError::Invalid(format!(
                "a shard holds {} results for a campaign of {} runs",
                r.results.len(),
                r.config.runs
            )));
        }
    }
    for r in &reports[1..] {
        if let Some(d) = first.first_difference(&r.config) {
            return Err(CampaignError::Mismatch {
                what: d.what,
                left: d.left,
                right: d.right,
            });
        }
    }
    let mut seen = BTreeSet::new();
    let mut results = Vec::new();
    for r in reports {
        for res in r.results {
            if res.index >= first.runs {
                return Err(CampaignError::Invalid(format!(
                    "run {} is beyond the campaign's {} runs",
                    res.index, first.runs
                )));
            }
            if !seen.insert(res.index) {
                return Err(CampaignError::Duplicate(res.index));
            }
            results.push(res);
        }
    }
    let count = first.runs - seen.len() as u64;
    if count > 0 {
        // `seen` holds indices below `runs`, so the first gap is at most `seen.len()`.
        let first_missing = (0..first.runs).find(|i| !seen.contains(i)).unwrap_or(0);
        return Err(CampaignError::Missing {
            count,
            runs: first.runs,
            first: first_missing,
        });
    }
    Ok(CampaignReport::new(first, None, results))
}

/// The path of a replayed run: corridor boundaries, centre line, keep-out circles, the stop
/// line's position on the road, and the driven path.
pub fn replay_chart(case: &CampaignCase, world: &World, record: &RunRecord) -> Chart {
    let (left, right) = world.road.boundary_polylines();
    let end = record.steps.last().map_or(0.0, |_| {
        world
            .road
            .project(record.final_state.x, record.final_state.y)
            .s
    }) + 20.0;
    let keep = |p: &Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        world
            .road
            .points()
            .iter()
            .zip(p)
            .filter(|(rp, _)| rp.s <= end)
            .map(|(_, q)| *q)
            .collect()
    };
    let centre: Vec<(f64, f64)> = world
        .road
        .points()
        .iter()
        .filter(|p| p.s <= end)
        .map(|p| (p.x, p.y))
        .collect();
    let path: Vec<(f64, f64)> = record
        .steps
        .iter()
        .map(|r| (r.state.x, r.state.y))
        .chain(std::iter::once((
            record.final_state.x,
            record.final_state.y,
        )))
        .collect();
    let mut circles: Vec<(f64, f64, f64)> = world
        .obstacles_sized(ObstacleSizes::PointMass)
        .iter()
        .map(|o| (o.x, o.y, o.radius))
        .collect();
    for (o, r) in world
        .obstacles_sized(ObstacleSizes::PointMass)
        .iter()
        .zip(&case.obstacle_radii_m)
    {
        circles.push((o.x, o.y, *r));
    }
    let mut series = vec![
        Series::new("corridor left", keep(&left), 7).dashed(),
        Series::new("corridor right", keep(&right), 7).dashed(),
        Series::new("centre line", centre, 2).dashed(),
        Series::new("path (true plant state)", path, 0),
    ];
    if let Some(line) = world.stop_line_s() {
        let p = world.road.at(line);
        let (sn, cs) = p.heading.sin_cos();
        let c = world.road.at(line);
        series.push(Series::new(
            "stop line",
            vec![
                (p.x - sn * c.left, p.y + cs * c.left),
                (p.x + sn * c.right, p.y - cs * c.right),
            ],
            3,
        ));
    }
    Chart {
        title: format!(
            "campaign {}:{} ({:?}, v_des {:.1} m/s)",
            case.seed,
            case.index,
            case.event,
            case.desired_speed_mps()
        ),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series,
        circles,
        vertical_lines: Vec::new(),
    }
}

/// Writes the replay chart of a run to `<base>.png` and `<base>.svg`.
///
/// # Errors
/// [`PlotError`].
pub fn write_replay_chart(
    case: &CampaignCase,
    world: &World,
    record: &RunRecord,
    base: &std::path::Path,
) -> Result<(), PlotError> {
    corridor_sim::plot::write_chart(&replay_chart(case, world, record), base)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_is_the_reference_sequence() {
        // First outputs of SplitMix64 from seed 1234567 (the reference implementation's).
        let mut g = SplitMix64::new(1_234_567);
        let first: Vec<u64> = (0..3).map(|_| g.next_u64()).collect();
        assert_eq!(
            first,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423
            ]
        );
    }

    #[test]
    fn generation_is_deterministic_and_seeds_differ() {
        let car = PlannerCar::default();
        assert_eq!(generate(7, 3, &car), generate(7, 3, &car));
        assert_ne!(generate(7, 3, &car).scenario, generate(7, 4, &car).scenario);
        assert_ne!(generate(7, 3, &car).scenario, generate(8, 3, &car).scenario);
        // The scenario does not depend on the car; the plant's geometry scales with it.
        let paper = generate(7, 3, &PlannerCar::paper());
        assert_eq!(paper.scenario, generate(7, 3, &car).scenario);
        assert_ne!(run_seed(1, 2), run_seed(2, 1));
    }

    #[test]
    fn generated_cases_are_feasible_by_construction() {
        let mut events = BTreeMap::new();
        let mut profiles = BTreeMap::new();
        let car = PlannerCar::default();
        for seed in [0u64, 1, 42, u64::MAX] {
            for index in 0..500 {
                let case = generate(seed, index, &car);
                if let Err(e) = case.check_feasibility() {
                    panic!("{e}");
                }
                *events.entry(format!("{:?}", case.event)).or_insert(0) += 1;
                if let Some(p) = case.lead_profile {
                    *profiles.entry(p).or_insert(0) += 1;
                }
            }
        }
        // Every kind of event and of lead speed profile is generated.
        assert_eq!(events.len(), 4, "{events:?}");
        assert_eq!(profiles.len(), 5, "{profiles:?}");
    }

    #[test]
    fn the_check_catches_broken_promises() {
        let car = PlannerCar::default();
        let case = (0..200)
            .map(|i| generate(5, i, &car))
            .find(|c| c.event == EventKind::Obstacles)
            .unwrap();
        let mut bad = case.clone();
        let ConstraintSpec::KeepOutCircle { lateral_m, .. } = &mut bad.scenario.constraints[0]
        else {
            panic!("obstacle case has a keep-out circle first");
        };
        *lateral_m = 0.0; // centred: no free band on a narrow corridor or too little on any
        bad.obstacle_radii_m[0] = 5.0 - CAR_RADIUS_M - KEEP_OUT_MARGIN_M;
        if let ConstraintSpec::KeepOutCircle {
            radius_m,
            point_mass_radius_m,
            s_m,
            ..
        } = &mut bad.scenario.constraints[0]
        {
            *radius_m = bad.obstacle_radii_m[0];
            *point_mass_radius_m = Some(5.0);
            *s_m += 10.0; // still beyond the stopping distance
        }
        let err = bad.check_feasibility().unwrap_err();
        assert!(err.what.contains("free band"), "{err}");
        let mut fast = case.clone();
        fast.scenario.initial_state.speed_mps = 40.0;
        assert!(fast.check_feasibility().is_err());
        // No room to swerve: the first obstacle right beyond the stopping distance, with
        // its only free band on the far side of the start.
        let mut close = case.clone();
        let v0 = close.scenario.initial_state.speed_mps;
        let start_s = close.scenario.initial_state.s_m;
        close.scenario.desired_speed = SpeedSpec::Constant { speed_mps: v0 };
        close.scenario.initial_state.lateral_m = 0.0;
        close.scenario.constraints.truncate(1);
        close.obstacle_radii_m.truncate(1);
        if let ConstraintSpec::KeepOutCircle {
            s_m,
            point_mass_radius_m: Some(keep_out),
            ..
        } = &mut close.scenario.constraints[0]
        {
            *s_m = start_s + v0 * v0 / (2.0 * DESIGN_DECEL_MPS2) + 5.0 + *keep_out + 0.01;
        }
        let err = close.check_feasibility().unwrap_err();
        assert!(err.what.contains("swerve"), "{err}");
        // A car that cannot turn or brake as the generator assumes is refused by name.
        let mut timid = case.clone();
        timid.planner_car.limits.lateral_accel_max_mps2 = Some(1.0);
        assert!(timid
            .check_feasibility()
            .unwrap_err()
            .what
            .contains("lateral limit"));
        let mut weak = case.clone();
        weak.planner_car.limits.accel_min_mps2 = -3.0;
        assert!(weak
            .check_feasibility()
            .unwrap_err()
            .what
            .contains("brakes"));
        let mut mismatch = case;
        mismatch.plant_l_r_m = 2.10 * 1.5;
        assert!(mismatch
            .check_feasibility()
            .unwrap_err()
            .what
            .contains("l_r"));
    }

    #[test]
    fn the_check_catches_broken_lead_promises() {
        let car = PlannerCar::default();
        let case = (0..400)
            .map(|i| generate(5, i, &car))
            .find(|c| c.lead_profile == Some(LeadProfile::Stop))
            .unwrap();
        case.check_feasibility().unwrap();
        fn lead(c: &mut CampaignCase) -> (&mut f64, &mut Vec<LeadSpeedChange>) {
            match &mut c.scenario.constraints[0] {
                ConstraintSpec::LeadVehicle {
                    start_s_m,
                    speed_changes,
                    ..
                } => (start_s_m, speed_changes),
                _ => panic!("lead case has its lead first"),
            }
        }
        // A lead braking harder than the car's reserve allows.
        let mut hard = case.clone();
        lead(&mut hard).1[0].accel_mps2 = 4.5;
        let err = hard.check_feasibility().unwrap_err();
        assert!(err.what.contains("m/s²"), "{err}");
        // A start gap the witness cannot keep: the lead 2 m beyond the minimum gap.
        let mut near = case.clone();
        let min_gap = near.scenario.world().unwrap().lead_s(0.0).unwrap().1;
        let start = near.scenario.initial_state.s_m;
        *lead(&mut near).0 = start + min_gap + 2.0;
        let err = near.check_feasibility().unwrap_err();
        assert!(err.what.contains("witness closing"), "{err}");
        // The witness: a follower at 20 m/s behind a lead at 10 m/s that stops at 3 m/s²
        // from 1 s: it holds 20 m/s for one period, then brakes at 2.5 m/s² to a stop
        // (0.075 · 20 + 20² / 5 = 81.5 m); the lead covers 10 + 10² / 6 = 26.67 m.
        let stop = [LeadSpeedChange {
            start_t_s: 1.0,
            speed_mps: 0.0,
            accel_mps2: 3.0,
        }];
        let closing = lead_witness_closing_m(20.0, 10.0, &stop, 30.0);
        assert!(
            (closing - (81.5 - (10.0 + 100.0 / 6.0))).abs() < 1e-3,
            "{closing}"
        );
        // Behind a constant lead at the same speed nothing closes.
        assert!(lead_witness_closing_m(10.0, 10.0, &[], 10.0) < 1e-12);
        // Following at the lead's speed: a few centimetres at the strongest lead braking.
        let c = following_closing_m(LEAD_DECEL_MAX_MPS2, 5.0);
        assert!(c > 0.0 && c < 0.03, "{c}");
    }

    #[test]
    fn a_panic_or_an_error_in_a_run_is_counted_not_fatal() {
        let case = generate(3, 0, &PlannerCar::default());
        let (record, result) = run_case_with(&case, None, &|| panic!("solver factory exploded"));
        assert!(record.is_none());
        assert_eq!(
            result.outcome,
            Outcome::Panic {
                message: "solver factory exploded".into()
            }
        );
        let (_, refused) = run_case_with(&case, None, &|| Err("no such backend".into()));
        assert!(
            matches!(refused.outcome, Outcome::Error { ref message } if message == "no such backend")
        );
        let mut refused = refused;
        refused.index = 1;
        let report =
            CampaignReport::new(CampaignConfig::new(3, 2, "x"), None, vec![result, refused]);
        assert_eq!((report.totals.panics, report.totals.errors), (1, 1));
        assert_eq!(report.worst[0].class, 6);
        assert!(report.worst[0].verdict.contains("exploded"));
    }

    #[test]
    fn shards_partition_the_runs() {
        let runs = 23;
        let mut all: Vec<u64> = (0..4)
            .flat_map(|k| {
                Shard { index: k, count: 4 }
                    .indices(runs)
                    .collect::<Vec<_>>()
            })
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..runs).collect::<Vec<_>>());
        assert_eq!(Shard::parse("1/4").unwrap(), Shard { index: 1, count: 4 });
        for bad in ["4/4", "1/0", "x/2", "3"] {
            assert!(
                matches!(Shard::parse(bad), Err(CampaignError::BadShard(_))),
                "{bad}"
            );
        }
        assert_eq!(parse_replay("7:42").unwrap(), (7, 42));
        assert!(parse_replay("7-42").is_err());
    }

    #[test]
    fn shard_lengths_match_their_indices_and_bad_shards_have_none() {
        for runs in [0, 1, 5, 23] {
            for count in 1..6 {
                for index in 0..count {
                    let sh = Shard { index, count };
                    assert_eq!(
                        sh.len(runs),
                        sh.indices(runs).count() as u64,
                        "{sh:?} {runs}"
                    );
                }
            }
        }
        for bad in [Shard { index: 0, count: 0 }, Shard { index: 3, count: 2 }] {
            assert!(bad.check().is_err(), "{bad:?}");
            assert_eq!(bad.indices(10).count(), 0);
            assert_eq!(bad.len(10), 0);
        }
    }

    #[test]
    fn run_counts_over_the_limit_are_refused_before_allocating() {
        let config = CampaignConfig::new(1, u64::MAX, "ipopt");
        let err = run_campaign(&config, None, &mut |_, _| {}).unwrap_err();
        assert!(err.to_string().contains("MAX_RUNS"), "{err}");
        assert!(err.to_string().contains(&u64::MAX.to_string()), "{err}");
        let config = CampaignConfig::new(1, 4, "ipopt");
        let bad = Some(Shard { index: 0, count: 0 });
        assert!(run_campaign(&config, bad, &mut |_, _| {}).is_err());

        // A shard file whose header asks for more runs than the limit, or whose shard is
        // impossible: refused before `merge` allocates by those numbers.
        let mut huge = CampaignReport::new(config.clone(), None, vec![fake(&config, 0, 0)]);
        huge.config.runs = u64::MAX;
        let err = merge(vec![huge]).unwrap_err();
        assert!(err.to_string().contains("MAX_RUNS"), "{err}");
        let mut impossible = CampaignReport::new(config.clone(), None, vec![fake(&config, 0, 0)]);
        impossible.shard = Some(Shard { index: 5, count: 0 });
        assert!(matches!(
            merge(vec![impossible]),
            Err(CampaignError::BadShard(_))
        ));
        let many: Vec<RunResult> = (0..5).map(|i| fake(&config, i % 4, 0)).collect();
        let err = merge(vec![CampaignReport::new(config.clone(), None, many)]).unwrap_err();
        assert!(err.to_string().contains("5 results"), "{err}");
    }

    fn fake(config: &CampaignConfig, index: u64, fallbacks: usize) -> RunResult {
        let mut r = RunResult::blank(&config.case(index));
        r.steps = 10;
        r.fallbacks = fallbacks;
        r.status_counts.insert("solved".into(), 10 - fallbacks);
        r
    }

    #[test]
    fn merge_refuses_other_campaigns_and_gaps() {
        let a = CampaignConfig::new(1, 4, "ipopt");
        let results: Vec<RunResult> = (0..4).map(|i| fake(&a, i, (i % 2) as usize)).collect();
        let whole = CampaignReport::new(a.clone(), None, results.clone());
        let shard = |k: u64| {
            let sh = Shard { index: k, count: 2 };
            let rs = results
                .iter()
                .filter(|r| r.index % 2 == k)
                .cloned()
                .collect();
            CampaignReport::new(a.clone(), Some(sh), rs)
        };
        assert_eq!(merge(vec![shard(1), shard(0)]).unwrap(), whole);
        assert_eq!(whole.totals.fallback_steps, 2);
        assert_eq!(whole.worst.len(), 2);
        assert!(whole.worst[0].replay.contains("--replay 1:"));
        let other_seed = CampaignReport::new(CampaignConfig::new(2, 4, "ipopt"), None, vec![]);
        assert!(matches!(
            merge(vec![shard(0), other_seed]),
            Err(CampaignError::Mismatch { what: "seed", .. })
        ));
        let other_n = CampaignReport::new(CampaignConfig::new(1, 5, "ipopt"), None, vec![]);
        assert!(matches!(
            merge(vec![shard(0), other_n]),
            Err(CampaignError::Mismatch { what: "runs", .. })
        ));
        assert!(matches!(
            merge(vec![shard(0), shard(0)]),
            Err(CampaignError::Duplicate(0))
        ));
        assert!(matches!(
            merge(vec![shard(0)]),
            Err(CampaignError::Missing {
                count: 2,
                first: 1,
                ..
            })
        ));
        assert!(matches!(merge(vec![]), Err(CampaignError::Empty)));
        let back = CampaignReport::from_json(&whole.to_json().unwrap()).unwrap();
        assert_eq!(back, whole);
    }
}
