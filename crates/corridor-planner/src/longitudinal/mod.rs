//! The longitudinal stage of the default formulation: how fast the vehicle *can* go along the
//! corridor, before the NLP decides how to steer at that speed.
//!
//! Higher-level software asks for a desired speed without knowing the vehicle or which
//! constraints bind (the paper's API). Tracking that raw desired speed behind a slower lead, at
//! a stop line or into a bend too tight for the vehicle turns the unreachable part (weighted
//! 1e3) into an incentive to spend speed sideways: the NLP weaves. Production planners separate
//! the two questions (path–velocity decomposition); so does this stage. From the corridor
//! samples, the step's constraints and the vehicle's limits it computes the fastest speed
//! profile *a careful driver* would drive along the centre line:
//!
//! - **speed limits along the road**: the desired speed (a wish, approached at
//!   [`ReferenceSpeedSettings::comfort_decel_mps2`]) and the vehicle's own limits (top speed,
//!   and `sqrt(a_lat,max / |kappa|)` in bends: met at any braking), so the profile slows
//!   *before* a bend, not in it;
//! - **progress caps in time**: at every horizon step `k`, the first arc length at which the
//!   step's constraints block the whole cross-section of the corridor (a stop line, the gap
//!   behind a lead, a keep-out circle wider than the road), less
//!   [`ReferenceSpeedSettings::cap_margin_m`];
//! - **comfort**: the acceleration changes by at most
//!   [`ReferenceSpeedSettings::comfort_jerk_mps3`], and from every state a braking that builds
//!   up at that jerk to the comfort deceleration still keeps every limit and cap, also behind
//!   a lead that starts braking at the comfort deceleration now (the following distance);
//! - **safety**: from every state full braking at once stays behind every cap and behind a
//!   lead that brakes at [`ReferenceSpeedSettings::lead_decel_mps2`] now.
//!
//! Where comfort cannot be kept, the profile brakes harder, in tiers (`docs/formulation.md`).
//!
//! The result replaces the desired speed in the NLP's speed term. Since the profile is
//! reachable driving straight along the centre line, and the caps keep it short of the
//! constraints by a margin, the NLP's hard constraints stay inactive while it tracks the
//! profile: no multiplier of a binding gap couples speed to lateral motion, and no speed
//! deficit remains that lateral motion could buy back.
//!
//! Everything here is along the centre line (`s`, m, from the vehicle's projection) and in
//! horizon steps (`k = 1..=N`, step `k` at time `t_k`). Allocation-free after the first call
//! ([`SpeedProfile`] keeps its buffers).

use crate::settings_error::{AllowedRange, SettingsError};
use corridor_api::{Constraint, CorridorSample};

/// Settings of the longitudinal stage ([`crate::CarefulOptions::reference_speed`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSpeedSettings {
    /// Deceleration the profile plans with for slowing down (to a speed limit ahead, behind a
    /// cap), m/s² (> 0, default 2.0): a careful driver's braking. Where that is not enough the
    /// profile brakes with the vehicle's full braking.
    pub comfort_decel_mps2: f64,
    /// Distance the profile keeps short of every progress cap, m (≥ 0, default 0.5): the NLP's
    /// hard constraint is then not active while it tracks the profile.
    pub cap_margin_m: f64,
    /// How fast the profile changes its acceleration when it can, m/s³ (> 0, default 2.5,
    /// the comfort bound of adaptive cruise control, ISO 15622): braking builds up and eases
    /// off at this rate, and from every state a braking that builds up this way must still be
    /// enough. Where it is not (a lead braking harder than foreseen), the profile builds up
    /// its braking at this rate until holding it is enough, and brakes at once only where the
    /// emergency what-if demands it.
    pub comfort_jerk_mps3: f64,
    /// Deceleration assumed of a moving cap (a lead vehicle), m/s² (> 0); `None` (the
    /// default): the vehicle's own full braking. At every step the profile stays where full
    /// braking keeps it behind a lead that starts braking this hard then, whatever the
    /// constraints predict (a lead predicted at constant speed may brake) and beyond the
    /// horizon, about which they say nothing. With the vehicle's own braking this is the
    /// safe-distance rule without reaction time: at equal speeds it asks for no more than the
    /// constraints' gap.
    pub lead_decel_mps2: Option<f64>,
}

impl Default for ReferenceSpeedSettings {
    fn default() -> Self {
        Self {
            comfort_decel_mps2: 2.0,
            cap_margin_m: 0.5,
            comfort_jerk_mps3: 2.5,
            lead_decel_mps2: None,
        }
    }
}

impl ReferenceSpeedSettings {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first bad field (as `formulation.reference_speed.FIELD`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        use AllowedRange::{NonNegative, Positive};
        let r = self;
        Positive.check(
            "formulation.reference_speed.comfort_decel_mps2",
            r.comfort_decel_mps2,
        )?;
        Positive.check(
            "formulation.reference_speed.comfort_jerk_mps3",
            r.comfort_jerk_mps3,
        )?;
        if let Some(d) = r.lead_decel_mps2 {
            Positive.check("formulation.reference_speed.lead_decel_mps2", d)?;
        }
        NonNegative.check("formulation.reference_speed.cap_margin_m", r.cap_margin_m)?;
        Ok(())
    }
}

/// The vehicle's longitudinal and lateral limits the profile respects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileLimits {
    /// Highest speed, m/s.
    pub speed_max_mps: f64,
    /// Highest acceleration, m/s² (> 0).
    pub accel_max_mps2: f64,
    /// Strongest braking, m/s² (< 0).
    pub accel_min_mps2: f64,
    /// Largest lateral acceleration, m/s², if the vehicle has a limit.
    pub lateral_accel_max_mps2: Option<f64>,
}

/// One horizon step as the longitudinal stage sees it.
#[derive(Clone, Copy, Debug)]
pub struct ProfileStep<'a> {
    /// Arc length of the corridor sample along the centre line, m.
    pub s_m: f64,
    /// The corridor sample there.
    pub corridor: &'a CorridorSample,
    /// Curvature of the centre line there, 1/m.
    pub curvature: f64,
    /// The desired speed of the step, m/s.
    pub desired_speed_mps: f64,
    /// The step's constraints.
    pub constraints: &'a [Constraint],
    /// Duration of the step (from step `k - 1` to `k`), s.
    pub dt_s: f64,
}

/// The horizon as the longitudinal stage reads it: step `i` (0-based, horizon step `i + 1`).
pub trait ProfileInput {
    /// Number of horizon steps `N`.
    fn len(&self) -> usize;
    /// Whether there are no steps.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Step `i + 1`.
    fn step(&self, i: usize) -> ProfileStep<'_>;
}

impl ProfileInput for [ProfileStep<'_>] {
    fn len(&self) -> usize {
        <[ProfileStep<'_>]>::len(self)
    }
    fn step(&self, i: usize) -> ProfileStep<'_> {
        self[i]
    }
}

/// The profile's workspace and result.
#[derive(Clone, Debug, Default)]
pub struct SpeedProfile {
    /// Centre-line stations: station 0 is the vehicle's projection, station `k` step `k`'s
    /// sample, then one straight extension.
    stations: Vec<corridor::Station>,
    /// Braking envelopes of the speed limits at each station.
    envelope: Vec<corridor::Limits>,
    /// Progress cap of each step (index `k - 1`), m; infinite where nothing blocks.
    caps: Vec<f64>,
    /// Start time of each step (index `k - 1` holds `t_k`), s.
    times: Vec<f64>,
    /// The reference speed of each step (index `k - 1`), m/s.
    speeds: Vec<f64>,
    /// The reference's arc length at each step (index `k - 1`), m.
    positions: Vec<f64>,
    /// The reference's acceleration during each step (index `k - 1`, from `t_{k-1}` to `t_k`),
    /// m/s².
    accels: Vec<f64>,
    /// The longest step, s.
    dt_max: f64,
    /// Deceleration assumed of a moving cap (a lead) in the emergency what-if, m/s² (> 0).
    lead_decel: f64,
    /// The vehicle's full braking, m/s² (> 0).
    full_decel: f64,
    /// The comfort deceleration, m/s² (> 0).
    comfort_decel: f64,
}

impl SpeedProfile {
    /// The reference speed of step `k` (index `k - 1`), m/s, after [`SpeedProfile::compute`].
    pub fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    /// The reference's arc length along the centre line at each step (index `k - 1`), m.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The reference's acceleration from step `k - 1` to step `k` (index `k - 1`), m/s².
    pub fn accels(&self) -> &[f64] {
        &self.accels
    }

    /// The progress cap of each step (index `k - 1`), m, margin included; infinite where
    /// nothing blocks the corridor within reach.
    pub fn caps(&self) -> &[f64] {
        &self.caps
    }

    /// Computes the profile from the current speed `v0` (m/s) and acceleration `a0` (m/s²,
    /// the one applied in the last period: the profile's jerk is counted from it) over `steps`.
    pub fn compute(
        &mut self,
        v0: f64,
        a0: f64,
        steps: &(impl ProfileInput + ?Sized),
        limits: &ProfileLimits,
        settings: &ReferenceSpeedSettings,
    ) {
        self.speeds.clear();
        self.positions.clear();
        self.accels.clear();
        if steps.is_empty() {
            return;
        }
        self.comfort_decel = settings.comfort_decel_mps2;
        self.full_decel = (-limits.accel_min_mps2).max(settings.comfort_decel_mps2);
        self.fill_stations(steps, limits);
        self.fill_envelope(self.comfort_decel, self.full_decel);
        self.lead_decel = settings
            .lead_decel_mps2
            .unwrap_or(-limits.accel_min_mps2)
            .max(1e-3);
        self.fill_times(steps);
        let reach = Reach {
            v0: v0.max(0.0),
            accel_max: limits.accel_max_mps2.max(0.0),
            speed_max: limits.speed_max_mps,
        };
        self.fill_caps(steps, &reach, settings);
        let a0 = if a0.is_finite() { a0 } else { 0.0 };
        self.forward(v0.max(0.0), a0, steps, limits, settings);
    }

    fn fill_times(&mut self, steps: &(impl ProfileInput + ?Sized)) {
        self.times.clear();
        let mut t = 0.0;
        self.dt_max = 0.0;
        for i in 0..steps.len() {
            let st = steps.step(i);
            t += st.dt_s;
            self.dt_max = self.dt_max.max(st.dt_s);
            self.times.push(t);
        }
    }
}

/// The farthest the profile can be at a time: full acceleration from `v0` up to `speed_max`.
struct Reach {
    v0: f64,
    accel_max: f64,
    speed_max: f64,
}

impl Reach {
    fn speed_at(&self, t: f64) -> f64 {
        (self.v0 + self.accel_max * t).min(self.speed_max.max(self.v0))
    }

    fn at(&self, t: f64) -> f64 {
        if self.accel_max <= 0.0 || self.v0 >= self.speed_max {
            return self.v0 * t;
        }
        let t_top = (self.speed_max - self.v0) / self.accel_max;
        if t <= t_top {
            self.v0 * t + 0.5 * self.accel_max * t * t
        } else {
            self.v0 * t_top + 0.5 * self.accel_max * t_top * t_top + self.speed_max * (t - t_top)
        }
    }
}

mod braking;
mod corridor;
mod forward;
#[cfg(test)]
mod tests;
