//! The default formulation's longitudinal stage inside a planner step: the reference speed
//! replaces the desired speed in the NLP's speed term ([`crate::longitudinal`]).

use super::TrajectoryPlanner;
use crate::longitudinal::{ProfileInput, ProfileLimits, ProfileStep};
use corridor_models::VehicleModel;
use corridor_mpc::StepData;

/// How far below the desired speed (m/s) a step's reference must be for the longitudinal
/// stage to count as slowing the vehicle there: less is the lag of the jerk-limited ramp back
/// to the desired speed after a small speed error (the double lane change at a = 100 keeps
/// within 0.50 m with this, drifts to 0.65 m with 1e-3).
const REFERENCE_BELOW_DESIRED_MPS: f64 = 0.05;

/// The sampled horizon as the longitudinal stage reads it: with a body outline, the
/// constraints and corridors as they constrain the reference point.
struct SampledHorizon<'a> {
    steps: &'a [StepData],
    arc_lengths: &'a [f64],
    grid: &'a corridor_mpc::TimeGrid,
    /// Per step, the reference-point equivalents of the constraints (empty: the steps' own).
    point_constraints: &'a [Vec<corridor_api::Constraint>],
    /// Per step, the corridor narrowed by the body (empty: the steps' own).
    point_corridors: &'a [corridor_api::CorridorSample],
}

impl ProfileInput for SampledHorizon<'_> {
    fn len(&self) -> usize {
        self.steps.len()
    }

    fn step(&self, i: usize) -> ProfileStep<'_> {
        let st = &self.steps[i];
        ProfileStep {
            s_m: self.arc_lengths[i],
            corridor: self.point_corridors.get(i).unwrap_or(&st.corridor),
            curvature: st.curvature,
            desired_speed_mps: st.desired_speed,
            constraints: self
                .point_constraints
                .get(i)
                .map_or(&st.constraints[..], |c| &c[..]),
            dt_s: self.grid.interval(i),
        }
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Careful formulation with [`CarefulOptions::reference_speed`](crate::CarefulOptions::reference_speed):
    /// replaces each step's desired speed by the longitudinal stage's reference, the fastest
    /// speed the vehicle can drive along the centre line within the constraints and its
    /// limits, and drops the curvature from the speed term where the stage slows the vehicle
    /// (below). `v0`: the measured speed, m/s; the profile's jerk counts from the acceleration
    /// applied in the last period.
    pub(super) fn apply_reference_speed(&mut self, v0: f64) {
        let Some(settings) = self
            .settings
            .formulation
            .careful()
            .and_then(|o| o.reference_speed)
        else {
            return;
        };
        let limits = self.model.limits();
        let a0 = self.last_applied.map_or(0.0, |u| u.accel);
        let horizon = SampledHorizon {
            steps: &self.data.steps,
            arc_lengths: &self.scratch.arc_lengths,
            grid: &self.data.grid,
            point_constraints: &self.scratch.point_constraints,
            point_corridors: &self.scratch.point_corridors,
        };
        let profile_limits = ProfileLimits {
            speed_max_mps: limits.speed_max_mps,
            accel_max_mps2: limits.accel_max_mps2,
            accel_min_mps2: limits.accel_min_mps2,
            lateral_accel_max_mps2: limits.lateral_accel_limit(),
        };
        self.scratch
            .profile
            .compute(v0, a0, &horizon, &profile_limits, &settings);
        // Where the reference is below the desired speed anywhere in the horizon (a cap, a
        // bend or the vehicle's limit slows it), the speed term's centre-line factor
        // (`exp(kappa n)`) would only turn the tracking error into a pull to one side of a
        // bend (braking in a bend, the car drifted 0.3 m to the outside, and 0.19 m to the
        // inside when only the slowed steps dropped it): it is dropped for the whole problem.
        // Where the reference is the desired speed throughout, it stays: it stiffens the line
        // through bends.
        let speeds = self.scratch.profile.speeds();
        let slowed = self
            .data
            .steps
            .iter()
            .zip(speeds)
            .any(|(step, &v)| v < step.desired_speed - REFERENCE_BELOW_DESIRED_MPS);
        for (step, &v) in self.data.steps.iter_mut().zip(speeds) {
            step.desired_speed = v;
            if slowed {
                step.curvature = 0.0;
            }
        }
    }
}
