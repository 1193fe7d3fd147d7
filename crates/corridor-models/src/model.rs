//! The [`VehicleModel`] trait: what the planner knows about the car.

use crate::Scalar;
use corridor_api::{Control, State};
use std::fmt::Debug;

/// Number of controls of every model in this project: the API's [`Control`]
/// `u = [a, delta_f]` (m/s², rad).
pub const NU: usize = Control::DIM;

/// The limits the planner must respect: speed bounds, actuator limits, and the limits the
/// vehicle's model owns (lateral acceleration, steering rate).
///
/// Steering is symmetric: `-steer_max_rad <= delta_f <= steer_max_rad`. The two optional
/// limits mean "no limit" when `None` or `+infinity`; the transcription then adds no rows for
/// them (see [`Limits::lateral_accel_limit`], [`Limits::steer_rate_limit`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Lowest speed, m/s (0 for a car that does not reverse).
    pub speed_min_mps: f64,
    /// Highest speed, m/s.
    pub speed_max_mps: f64,
    /// Lowest longitudinal acceleration (strongest braking), m/s² (negative).
    pub accel_min_mps2: f64,
    /// Highest longitudinal acceleration, m/s².
    pub accel_max_mps2: f64,
    /// Largest front-wheel steering angle magnitude, rad (below pi/2).
    pub steer_max_rad: f64,
    /// Largest lateral acceleration magnitude the planner may plan for, m/s² (> 0), as the
    /// model defines it ([`VehicleModel::lateral_accel`]); `None` or infinite: no limit.
    /// Enforced as `|a_lat(z_k, u_k)| <= limit` at every stage with a control.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_accel_max_mps2: Option<f64>,
    /// Largest front-wheel steering rate magnitude, rad/s (> 0); `None` or infinite: no
    /// limit. Enforced between consecutive controls as
    /// `|delta_k - delta_{k-1}| <= steer_rate_max_radps * dt` (and between `u_0` and the
    /// previously applied control when the problem has one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steer_rate_max_radps: Option<f64>,
}

impl Limits {
    /// The paper's limits (section V-B): `0 <= v <= 50` m/s, `-5 <= a <= 2.5` m/s²,
    /// `|delta_f| <= pi/4` rad.
    pub const PAPER: Limits = Limits {
        speed_min_mps: 0.0,
        speed_max_mps: 50.0,
        accel_min_mps2: -5.0,
        accel_max_mps2: 2.5,
        steer_max_rad: std::f64::consts::FRAC_PI_4,
        lateral_accel_max_mps2: None,
        steer_rate_max_radps: None,
    };

    /// The lateral-acceleration limit, m/s², when there is one (`Some` and finite).
    pub fn lateral_accel_limit(&self) -> Option<f64> {
        self.lateral_accel_max_mps2.filter(|a| a.is_finite())
    }

    /// The steering-rate limit, rad/s, when there is one (`Some` and finite).
    pub fn steer_rate_limit(&self) -> Option<f64> {
        self.steer_rate_max_radps.filter(|r| r.is_finite())
    }

    /// `steer` (rad) moved towards `target` (rad) by at most the steering-rate limit over
    /// `dt` (s) from `previous` (rad); without a limit or a previous angle, `target` itself.
    pub fn rate_limited_steer(&self, previous: Option<f64>, target: f64, dt: f64) -> f64 {
        match (self.steer_rate_limit(), previous) {
            (Some(rate), Some(prev)) => target.clamp(prev - rate * dt, prev + rate * dt),
            _ => target,
        }
    }

    /// Control bounds `([a_min, -delta_max], [a_max, delta_max])` in the order of `u`.
    pub fn control_bounds(&self) -> ([f64; NU], [f64; NU]) {
        (
            [self.accel_min_mps2, -self.steer_max_rad],
            [self.accel_max_mps2, self.steer_max_rad],
        )
    }

    /// `u` clamped into the control bounds.
    pub fn clamp_control(&self, u: &Control) -> Control {
        Control::new(
            u.accel.clamp(self.accel_min_mps2, self.accel_max_mps2),
            u.steer.clamp(-self.steer_max_rad, self.steer_max_rad),
        )
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::PAPER
    }
}

/// A vehicle model: continuous dynamics `zdot = f(z, u)` written once, generic over the
/// scalar type, with its state dimension, bounds and a mapping to and from the API's
/// [`State`].
///
/// - The model state `z` has [`VehicleModel::NX`] components. Its first four are always the
///   API state `[x, y, psi, v]` (m, m, rad, m/s) **or** something [`VehicleModel::api_array`]
///   maps to it; a model with more states (lateral velocity, yaw rate, …) appends them.
/// - The control is always the API's `u = [a, delta_f]` (m/s², rad), see [`NU`].
/// - Evaluated on `f64`, [`VehicleModel::dynamics`] gives values; on a dual-number type
///   implementing [`Scalar`], exact derivatives. Nothing else about the model is ever
///   differentiated by hand.
pub trait VehicleModel: Clone + Debug + Send + Sync {
    /// Number of states.
    const NX: usize;
    /// Names of the states with their units, in order (for diagnostics and CSV headers).
    const STATE_NAMES: &'static [&'static str];

    /// A state vector over scalar `S`: `[S; NX]`.
    type Vector<S: Scalar>: Copy + Debug + AsRef<[S]> + AsMut<[S]>;

    /// A state vector whose component `i` is `f(i)`.
    fn vector<S: Scalar>(f: impl FnMut(usize) -> S) -> Self::Vector<S>;

    /// The continuous dynamics `zdot = f(z, u)` (units of each state per second).
    fn dynamics<S: Scalar>(&self, z: &Self::Vector<S>, u: &[S; NU]) -> Self::Vector<S>;

    /// Bounds on the state `(lower, upper)`, ±infinity where there is none.
    fn state_bounds(&self) -> (Self::Vector<f64>, Self::Vector<f64>);

    /// The limits (speed, acceleration, steering).
    fn limits(&self) -> &Limits;

    /// Control bounds `(lower, upper)` in the order `[a, delta_f]`.
    fn control_bounds(&self) -> ([f64; NU], [f64; NU]) {
        self.limits().control_bounds()
    }

    /// The model state for an API state; states the API does not carry (e.g. lateral
    /// velocity) are set to their steady-state value for straight driving (usually 0).
    fn model_state(&self, state: &State) -> Self::Vector<f64>;

    /// The lateral acceleration of the vehicle at state `z` under control `u`, m/s² (positive
    /// to the left), the quantity [`Limits::lateral_accel_max_mps2`] limits. Written once,
    /// generic over the scalar type, so the transcription differentiates it exactly.
    ///
    /// Default: `v * psidot` — the API speed times the yaw rate the dynamics give (the
    /// centripetal acceleration of steady cornering, without the sideslip-rate term). For the
    /// kinematic bicycle this is `v² / l_r * sin(beta)`. A model that knows better (the
    /// dynamic bicycle: `vydot + v_x r`) overrides it.
    fn lateral_accel<S: Scalar>(&self, z: &Self::Vector<S>, u: &[S; NU]) -> S {
        let p = self.api_array(z);
        let d = self.api_array(&self.dynamics(z, u));
        p[3] * d[2]
    }

    /// Index of the forward speed in the model state, if the model has one. The [`Plant`]
    /// clamps it at 0 after every substep: brakes stop a car, they do not drive it backwards
    /// (the dynamics alone would integrate `vdot = a < 0` past zero).
    ///
    /// [`Plant`]: crate::Plant
    fn forward_speed_index(&self) -> Option<usize> {
        None
    }

    /// The API state `[x, y, psi, v]` of a model state, generic so that constraints on the
    /// API state can be differentiated through it.
    fn api_array<S: Scalar>(&self, z: &Self::Vector<S>) -> [S; 4];

    /// [`VehicleModel::api_array`] as a [`State`].
    fn api_state(&self, z: &Self::Vector<f64>) -> State {
        State::from_array(self.api_array(z))
    }

    /// The body's outline around the reference point of [`VehicleModel::api_array`], if the
    /// vehicle has one: what the planner keeps inside the corridor and clear of obstacles.
    /// Default `None` (only the reference point is known).
    fn body(&self) -> Option<&crate::Body> {
        None
    }
}
