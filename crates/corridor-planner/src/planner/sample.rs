//! The three callables along the guess: the step's [`ProblemData`] (corridor samples,
//! desired speeds checked and clamped, user constraints, the lane-return heading and the
//! centre line's curvature of the default formulation).

use super::TrajectoryPlanner;
use crate::plan::{PlanError, SpeedClamp};
use corridor_api::{
    panic_message, wrap_angle, ApiError, Constraint, ConstraintGenerator, CorridorSample,
    DesiredSpeed, DriveableCorridor, State,
};
use corridor_models::{Limits, VehicleModel, NU};
use corridor_mpc::{BodyStations, CorridorFootprint, StepData};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Shortest look-ahead distance of the lane-return vector field, m.
const RETURN_LOOKAHEAD_MIN_M: f64 = 5.0;

/// Below this spacing of two corridor samples (m) the planner does not divide their heading
/// change by it to estimate the centre line's curvature, but keeps the previous estimate.
const CURVATURE_MIN_SPACING_M: f64 = 0.05;

/// The three callables of higher-level software for one step.
#[derive(Clone, Copy)]
pub(super) struct Callables<'a> {
    /// `desired_speed(x, y, k)`, m/s.
    pub(super) desired_speed: &'a dyn DesiredSpeed,
    /// `driveable_corridor(x, y, s)`.
    pub(super) corridor: &'a dyn DriveableCorridor,
    /// `constraint_generator(z, k)`.
    pub(super) constraints: &'a dyn ConstraintGenerator,
}

/// Calls `f` (the callable named `callable`, at horizon step `k`), turning a panic into
/// [`PlanError::CallablePanicked`].
pub(super) fn guarded<T>(
    callable: &'static str,
    k: usize,
    f: impl FnOnce() -> T,
) -> Result<T, PlanError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| PlanError::CallablePanicked {
        callable,
        k,
        message: panic_message(&*p),
    })
}

/// A desired speed from higher-level software for horizon step `k`: NaN or infinite is an
/// error naming `k` and the value, and so is a negative one for a vehicle that does not
/// reverse (`speed_min_mps >= 0`); any other value outside the vehicle's speed limits is
/// clamped into them and recorded in `clamp` (higher-level software does not know the
/// vehicle's limits, so asking for more than it can do is not an error).
fn check_desired_speed(
    k: usize,
    value: f64,
    limits: &Limits,
    clamp: &mut Option<SpeedClamp>,
) -> Result<f64, ApiError> {
    if !value.is_finite() {
        return Err(ApiError::NonFiniteDesiredSpeed { k, value });
    }
    if value < 0.0 && limits.speed_min_mps >= 0.0 {
        return Err(ApiError::DesiredSpeedOutOfRange {
            k,
            value,
            min: 0.0,
            max: limits.speed_max_mps,
        });
    }
    let used = value.clamp(limits.speed_min_mps, limits.speed_max_mps);
    if used != value {
        match clamp {
            Some(c) => c.steps += 1,
            None => {
                *clamp = Some(SpeedClamp {
                    k,
                    requested: value,
                    used,
                    steps: 1,
                })
            }
        }
    }
    Ok(used)
}

/// The arc length of the guess from `z_0`, m, walked one step at a time.
struct ArcLength {
    /// Arc length up to the last position, m.
    s: f64,
    /// The last position `(x, y)`, m.
    last: (f64, f64),
}

impl ArcLength {
    fn from(state: &State) -> Self {
        Self {
            s: 0.0,
            last: (state.x, state.y),
        }
    }

    /// The arc length up to `zk`, m.
    fn to(&mut self, zk: &State) -> f64 {
        self.s += ((zk.x - self.last.0).powi(2) + (zk.y - self.last.1).powi(2)).sqrt();
        self.last = (zk.x, zk.y);
        self.s
    }
}

/// The centre line's curvature estimate of the default formulation, carried along the steps.
#[derive(Default)]
struct Curvature {
    /// Arc length of the previous step's sample, m.
    previous_s: f64,
    /// The estimate of the previous step, 1/m.
    previous: f64,
}

impl Curvature {
    /// Sets the previous step's curvature from its sample and this one (`sample` at arc
    /// length `s`): their heading change over their spacing, or the estimate before it when
    /// they are closer than [`CURVATURE_MIN_SPACING_M`].
    fn set_previous(&mut self, previous: Option<&mut StepData>, sample: &CorridorSample, s: f64) {
        if let Some(prev) = previous {
            let ds = s - self.previous_s;
            if ds > CURVATURE_MIN_SPACING_M {
                prev.curvature = wrap_angle(sample.heading - prev.corridor.heading) / ds;
            } else {
                prev.curvature = self.previous;
            }
            self.previous = prev.curvature;
        }
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Fills this step's problem data from the measured model state `z0` (API state `state`)
    /// and the callables along the guess; returns the desired-speed clamp to report.
    pub(super) fn fill_problem(
        &mut self,
        z0: &M::Vector<f64>,
        state: &State,
        callables: &Callables<'_>,
    ) -> Result<Option<SpeedClamp>, PlanError> {
        self.data.steps.clear();
        self.fill_header(z0, state);
        let clamp = self.sample_steps(state, callables)?;
        self.apply_reference_speed(state.v);
        // (Into the last step's vector: no allocation once the size is set.)
        match self.data.initial_guess.as_mut() {
            Some(g) => g.clone_from(&self.guess),
            None => self.data.initial_guess = Some(self.guess.clone()),
        }
        Ok(clamp)
    }

    /// The problem data that does not depend on the callables: initial state, previous
    /// control, weights and the formulation's terms.
    fn fill_header(&mut self, z0: &M::Vector<f64>, state: &State) {
        self.data.initial_state = *state;
        // The full model state only when it says more than the API state does.
        let z_api = self.model.model_state(state);
        if z_api.as_ref() == z0.as_ref() {
            self.data.initial_model_state = None;
        } else {
            let m = self.data.initial_model_state.get_or_insert_with(Vec::new);
            m.clear();
            m.extend_from_slice(z0.as_ref());
        }
        let careful = self.settings.formulation.careful().is_some();
        self.data.previous_control = if careful { self.last_applied } else { None };
        self.data.weights = self.settings.weights;
        self.data.speed_term = self.settings.formulation.speed_term();
        self.data.corridor = self.settings.formulation.corridor();
        self.data.footprint = self
            .outline
            .as_ref()
            .map_or(CorridorFootprint::ReferencePoint, |o| {
                o.corridor_footprint()
            });
    }

    /// Steps `1..=N`: each callable at the guessed state (the corridor at the guess's arc
    /// length), checked, into `data.steps`.
    fn sample_steps(
        &mut self,
        state: &State,
        callables: &Callables<'_>,
    ) -> Result<Option<SpeedClamp>, PlanError> {
        let limits = *self.model.limits();
        let mut clamp: Option<SpeedClamp> = None;
        let mut arc = ArcLength::from(state);
        let mut curvature = Curvature::default();
        self.scratch.arc_lengths.clear();
        self.scratch.point_constraints.clear();
        self.scratch.point_corridors.clear();
        for k in 1..=self.settings.horizon.steps() {
            let zk = self.guess_state(k);
            let s = arc.to(&zk);
            let sample = guarded("driveable_corridor", k, || {
                callables.corridor.driveable_corridor(state.x, state.y, s)
            })?;
            sample.validate(k)?;
            let body_corridor = self.body_stations(state, callables, k, s)?;
            let v_des = guarded("desired_speed", k, || {
                callables.desired_speed.desired_speed(zk.x, zk.y, k)
            })?;
            let v_des = check_desired_speed(k, v_des, &limits, &mut clamp)?;
            let cons = guarded("constraint_generator", k, || {
                callables.constraints.constraint_generator(&zk, k)
            })?;
            for (i, c) in cons.iter().enumerate() {
                c.validate(k, i)?;
            }
            let cons = self.on_footprint(cons, &sample);
            let desired_heading = self.desired_heading(&sample, &zk, v_des);
            // Careful formulation: the centre line's curvature between the previous sample
            // and this one (set on the previous step; the last step repeats it).
            if self.settings.formulation.careful().is_some() {
                curvature.set_previous(self.data.steps.last_mut(), &sample, s);
            }
            curvature.previous_s = s;
            self.scratch.arc_lengths.push(s);
            self.data.steps.push(StepData {
                corridor: sample,
                desired_speed: v_des,
                constraints: cons,
                desired_heading,
                curvature: curvature.previous,
                body_corridor,
            });
        }
        Ok(clamp)
    }

    /// With a body outline, the corridor at its front and rear stations for step `k` (the
    /// guess's arc length `s` plus the front overhang and minus the rear one, no further back
    /// than the measured position, where the corridor starts), checked like the step's own.
    fn body_stations(
        &self,
        state: &State,
        callables: &Callables<'_>,
        k: usize,
        s: f64,
    ) -> Result<Option<BodyStations>, PlanError> {
        let Some(outline) = &self.outline else {
            return Ok(None);
        };
        let body = outline.body();
        let at = |station: f64| -> Result<CorridorSample, PlanError> {
            let sample = guarded("driveable_corridor", k, || {
                callables
                    .corridor
                    .driveable_corridor(state.x, state.y, station)
            })?;
            sample.validate(k)?;
            Ok(sample)
        };
        Ok(Some(BodyStations {
            front: at(s + body.front_m)?,
            rear: at((s - body.rear_m).max(0.0))?,
        }))
    }

    /// The rows of `cons` on the body outline ([`BodyOutline::applied`]), recording their
    /// reference-point equivalents and the narrowed corridor for the planner's own reasoning;
    /// `cons` itself without an outline.
    fn on_footprint(&mut self, cons: Vec<Constraint>, sample: &CorridorSample) -> Vec<Constraint> {
        let Some(outline) = &self.outline else {
            return cons;
        };
        let mut rows = Vec::with_capacity(cons.len() * outline.circles().len());
        for c in &cons {
            outline.applied(c, &mut rows);
        }
        let point = cons
            .iter()
            .map(|c| outline.point_equivalent(c, sample.heading))
            .collect();
        self.scratch.point_constraints.push(point);
        self.scratch.point_corridors.push(outline.narrowed(sample));
        rows
    }

    /// Careful formulation: the desired velocity points back towards the centre line (a
    /// vector field closing a lateral offset over `lane_return_time_s` of travel), rad.
    fn desired_heading(&self, sample: &CorridorSample, zk: &State, v_des: f64) -> Option<f64> {
        let t = self.settings.formulation.careful()?.lane_return_time_s?;
        let offset = sample.lateral_offset(zk.x, zk.y);
        let lookahead = (v_des.max(zk.v) * t).max(RETURN_LOOKAHEAD_MIN_M);
        Some(sample.heading - (offset / lookahead).atan())
    }

    /// Step `i + 1`'s corridor and constraints as they constrain the reference point: with a
    /// body outline, the narrowed corridor and the constraints' point equivalents (see
    /// [`BodyOutline::point_equivalent`](crate::BodyOutline::point_equivalent)), else the
    /// problem's own.
    pub(super) fn reference_step(&self, i: usize) -> (&CorridorSample, &[Constraint]) {
        let st = &self.data.steps[i];
        match (
            self.scratch.point_corridors.get(i),
            self.scratch.point_constraints.get(i),
        ) {
            (Some(c), Some(cons)) => (c, cons),
            _ => (&st.corridor, &st.constraints),
        }
    }

    /// The API state of the guess at step `k`.
    pub(super) fn guess_state(&self, k: usize) -> State {
        let start = k * (M::NX + NU);
        let z = M::vector(|i| self.guess[start + i]);
        self.model.api_state(&z)
    }
}
