//! The kinematic bicycle model of the paper (eq. 1–2).

use crate::config::{ConfigError, Geometry, ModelKind, VehicleConfig};
use crate::model::{Limits, VehicleModel, NU};
use crate::{Body, Scalar};
use corridor_api::State;

/// The kinematic bicycle (paper eq. 1–2, Kong et al. 2015), state `z = [x, y, psi, v]`:
///
/// ```text
/// beta   = atan(l_r / (l_f + l_r) * tan(delta_f))
/// xdot   = v cos(psi + beta)
/// ydot   = v sin(psi + beta)
/// psidot = v / l_r * sin(beta)
/// vdot   = a
/// ```
///
/// `(x, y)` is the centre of mass (m), `psi` the heading (rad), `v` the speed (m/s),
/// `a` the longitudinal acceleration (m/s²), `delta_f` the front steering angle (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicBicycle {
    l_f: f64,
    l_r: f64,
    limits: Limits,
    body: Option<Body>,
}

impl KinematicBicycle {
    /// The paper's car: `l_r = 2.10` m, `l_f = 2.67` m, [`Limits::PAPER`], and the body
    /// outline of the embedded preset [`crate::PAPER_CAR_TOML`] (ours: the paper gives no
    /// dimensions), with which it is identical.
    pub const fn paper() -> Self {
        Self {
            l_f: 2.67,
            l_r: 2.10,
            limits: Limits::PAPER,
            body: Some(Body::PAPER_CAR),
        }
    }

    /// A bicycle with centre-of-mass-to-axle distances `l_f_m`, `l_r_m` (m) and `limits`.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key (`geometry.l_f_m`, `limits.steer_max_rad`,
    /// …) of the first value that is not finite, not positive, or inconsistent.
    pub fn new(l_f_m: f64, l_r_m: f64, limits: Limits) -> Result<Self, ConfigError> {
        let geometry = Geometry { l_f_m, l_r_m };
        geometry.validate()?;
        crate::config::validate_limits(&limits)?;
        Ok(Self {
            l_f: l_f_m,
            l_r: l_r_m,
            limits,
            body: None,
        })
    }

    /// The same bicycle with the body outline `body` (`None`: the reference point only).
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the `body.*` key of a dimension that is not finite
    /// and positive or does not reach an axle ([`Body::validate`]).
    pub fn with_body(mut self, body: Option<Body>) -> Result<Self, ConfigError> {
        self.body = Body::checked(body, self.l_f, self.l_r)?;
        Ok(self)
    }

    /// The bicycle described by a vehicle configuration, with the road's limits applied
    /// ([`VehicleConfig::effective_limits`]).
    ///
    /// # Errors
    /// [`ConfigError::WrongModel`] if the file describes another model, or as
    /// [`KinematicBicycle::new`].
    pub fn from_config(config: &VehicleConfig) -> Result<Self, ConfigError> {
        if config.model != ModelKind::KinematicBicycle {
            return Err(ConfigError::WrongModel {
                expected: ModelKind::KinematicBicycle.key(),
                found: config.model.key().to_string(),
            });
        }
        Self::new(
            config.geometry.l_f_m,
            config.geometry.l_r_m,
            config.effective_limits(),
        )?
        .with_body(config.body)
    }

    /// Distance from the centre of mass to the front axle, m.
    pub fn l_f(&self) -> f64 {
        self.l_f
    }

    /// Distance from the centre of mass to the rear axle, m.
    pub fn l_r(&self) -> f64 {
        self.l_r
    }

    /// The configuration this bicycle was built from (for logging and replay).
    pub fn config(&self) -> VehicleConfig {
        VehicleConfig {
            name: None,
            model: ModelKind::KinematicBicycle,
            geometry: Geometry {
                l_f_m: self.l_f,
                l_r_m: self.l_r,
            },
            limits: self.limits,
            body: self.body,
            dynamics: None,
            road: None,
        }
    }
}

impl Default for KinematicBicycle {
    fn default() -> Self {
        Self::paper()
    }
}

impl VehicleModel for KinematicBicycle {
    const NX: usize = 4;
    const STATE_NAMES: &'static [&'static str] = &["x_m", "y_m", "psi_rad", "v_mps"];

    type Vector<S: Scalar> = [S; 4];

    #[inline(always)]
    fn vector<S: Scalar>(f: impl FnMut(usize) -> S) -> [S; 4] {
        std::array::from_fn(f)
    }

    #[inline(always)]
    fn dynamics<S: Scalar>(&self, z: &[S; 4], u: &[S; NU]) -> [S; 4] {
        let [_, _, psi, v] = *z;
        let [a, delta] = *u;
        let beta = (delta.tan() * (self.l_r / (self.l_f + self.l_r))).atan();
        let (s, c) = (psi + beta).sin_cos();
        [v * c, v * s, v * beta.sin() / self.l_r, a]
    }

    /// `v psidot = v² / l_r * sin(beta)`, `beta = atan(l_r / (l_f + l_r) * tan(delta_f))`.
    #[inline(always)]
    fn lateral_accel<S: Scalar>(&self, z: &[S; 4], u: &[S; NU]) -> S {
        let v = z[3];
        let beta = (u[1].tan() * (self.l_r / (self.l_f + self.l_r))).atan();
        v * v * beta.sin() / self.l_r
    }

    fn state_bounds(&self) -> ([f64; 4], [f64; 4]) {
        let inf = f64::INFINITY;
        (
            [-inf, -inf, -inf, self.limits.speed_min_mps],
            [inf, inf, inf, self.limits.speed_max_mps],
        )
    }

    fn limits(&self) -> &Limits {
        &self.limits
    }

    fn body(&self) -> Option<&Body> {
        self.body.as_ref()
    }

    /// `v`, index 3.
    fn forward_speed_index(&self) -> Option<usize> {
        Some(3)
    }

    fn model_state(&self, state: &State) -> [f64; 4] {
        state.to_array()
    }

    #[inline(always)]
    fn api_array<S: Scalar>(&self, z: &[S; 4]) -> [S; 4] {
        *z
    }
}
