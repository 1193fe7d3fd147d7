//! The dynamic bicycle with linear tyres (Li et al.; Rajamani, ch. 2), blended smoothly to
//! the kinematic bicycle at low speed.

use crate::config::{ConfigError, DynamicParams, Geometry, ModelKind, VehicleConfig};
use crate::kinematic::KinematicBicycle;
use crate::model::{Limits, VehicleModel, NU};
use crate::{Body, Scalar};
use corridor_api::State;

/// Centre of the low-speed blend, m/s: at this longitudinal speed the dynamics are half the
/// dynamic and half the kinematic model.
pub const BLEND_SPEED_MPS: f64 = 6.0;
/// Width of the low-speed blend, m/s (the weight goes from 12 % to 88 % over `±width`).
pub const BLEND_WIDTH_MPS: f64 = 1.0;
/// Time constant with which the kinematic part pulls lateral velocity and yaw rate to their
/// kinematic values, s.
pub const RELAXATION_TIME_S: f64 = 0.1;
/// Speed floor in the tyre slip angles, m/s: `sqrt(v_x² + floor²)` replaces `v_x` in the
/// denominators (0.13 % change at 10 m/s; only matters where the blend has already switched
/// the dynamic part off).
pub const SLIP_SPEED_FLOOR_MPS: f64 = 0.5;

/// The dynamic bicycle with a linear tyre model, state
/// `z = [x, y, psi, v_x, v_y, r]` (m, m, rad, m/s, m/s, rad/s), control `u = [a, delta_f]`.
///
/// `(x, y)` is the centre of mass, `psi` the yaw angle, `v_x`/`v_y` the longitudinal/lateral
/// velocity of the centre of mass in the body frame, `r` the yaw rate, `a` the longitudinal
/// acceleration the drivetrain and brakes apply (m/s²), `delta_f` the front steering angle.
/// The dynamic part (axle cornering stiffnesses `C_f`, `C_r`, mass `m`, yaw inertia `I_z`):
///
/// ```text
/// alpha_f = delta_f - atan((v_y + l_f r) / v_s)      alpha_r = -atan((v_y - l_r r) / v_s)
/// F_yf = C_f alpha_f                                  F_yr = C_r alpha_r
/// v_s  = sqrt(v_x² + SLIP_SPEED_FLOOR_MPS²)
/// vxdot_dyn = r v_y - F_yf sin(delta_f) / m
/// vydot_dyn = (F_yf cos(delta_f) + F_yr) / m - v_x r
/// rdot_dyn  = (l_f F_yf cos(delta_f) - l_r F_yr) / I_z
/// ```
///
/// # Low speed
///
/// The slip angles divide by `v_x`: the lateral dynamics have eigenvalues of order
/// `-(C_f + C_r) / (m v_x)`, which at low speed are too fast for the planner's single RK4
/// step per period (unstable for `|lambda| dt > 2.8`, i.e. below ≈ 6 m/s for the sedan at
/// dt = 0.075 s) and singular at standstill. Below [`BLEND_SPEED_MPS`] the model therefore
/// blends to the kinematic bicycle written in the same states:
///
/// ```text
/// w(v_x)  = (1 + tanh((v_x - BLEND_SPEED_MPS) / BLEND_WIDTH_MPS)) / 2      (dynamic weight)
/// v_y,kin = v_x l_r tan(delta_f) / L,   r_kin = v_x tan(delta_f) / L,      L = l_f + l_r
/// xdot    = v_x cos psi - v_y sin psi,   ydot = v_x sin psi + v_y cos psi,   psidot = r
/// vxdot   = a + w vxdot_dyn
/// vydot   = w vydot_dyn + (1 - w) (v_y,kin - v_y) / RELAXATION_TIME_S
/// rdot    = w rdot_dyn  + (1 - w) (r_kin  - r)  / RELAXATION_TIME_S
/// ```
///
/// `v_y,kin`, `r_kin` are the kinematic bicycle's (`beta = atan(l_r tan delta / L)`,
/// `v_y = v_x tan beta`, `r = v sin beta / l_r`), which is also the limit the linear tyre
/// model tends to as `v_x -> 0` (slip angles forced to 0). Every term is C-infinity in
/// `(z, u)` (tanh, sqrt of a positive argument, atan, sin, cos, tan for `|delta| < pi/2`),
/// so the planner gets exact, continuous first and second derivatives everywhere. Below
/// ≈ 4 m/s (`w < 0.02`) the model is kinematic up to the relaxation lag of 0.1 s; above
/// ≈ 8 m/s (`w > 0.98`) it is the dynamic bicycle.
///
/// # The API state
///
/// [`VehicleModel::api_array`] maps `z` to `[x, y, psi, v_x]`: the API's speed `v` is the
/// **longitudinal** velocity of the centre of mass, so speed bounds and the desired speed act
/// on a state, and [`VehicleModel::model_state`] is its exact inverse with `v_y = r = 0`
/// (straight driving). It differs from the speed `sqrt(v_x² + v_y²)` by `v (1 - cos beta)`,
/// 0.14 % at a sideslip of 3°.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicBicycle {
    l_f: f64,
    l_r: f64,
    mass: f64,
    i_z: f64,
    c_f: f64,
    c_r: f64,
    limits: Limits,
    body: Option<Body>,
}

impl DynamicBicycle {
    /// A dynamic bicycle from its geometry (m), mass/inertia/tyres and limits.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key (`geometry.l_f_m`, `dynamics.mass_kg`, …)
    /// of the first value that is not finite, not positive or inconsistent (also a negative
    /// `limits.speed_min_mps`: the tyre model is for forward driving).
    pub fn new(
        geometry: Geometry,
        dynamics: DynamicParams,
        limits: Limits,
    ) -> Result<Self, ConfigError> {
        let config = VehicleConfig {
            name: None,
            model: ModelKind::DynamicBicycle,
            geometry,
            body: None,
            limits,
            dynamics: Some(dynamics),
            road: None,
        };
        config.validate()?;
        Ok(Self {
            l_f: geometry.l_f_m,
            l_r: geometry.l_r_m,
            mass: dynamics.mass_kg,
            i_z: dynamics.yaw_inertia_kgm2,
            c_f: dynamics.cornering_stiffness_front_n_per_rad,
            c_r: dynamics.cornering_stiffness_rear_n_per_rad,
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
    /// [`DynamicBicycle::new`].
    pub fn from_config(config: &VehicleConfig) -> Result<Self, ConfigError> {
        let Some(dynamics) = config
            .dynamics
            .filter(|_| config.model == ModelKind::DynamicBicycle)
        else {
            return Err(ConfigError::WrongModel {
                expected: ModelKind::DynamicBicycle.key(),
                found: config.model.key().to_string(),
            });
        };
        Self::new(config.geometry, dynamics, config.effective_limits())?.with_body(config.body)
    }

    /// The kinematic bicycle with the same geometry and limits (what a planner that does not
    /// know the tyres would use for this vehicle).
    pub fn kinematic_equivalent(&self) -> KinematicBicycle {
        KinematicBicycle::new(self.l_f, self.l_r, self.limits)
            .and_then(|k| k.with_body(self.body))
            .expect("validated at construction")
    }

    /// The weight `w(v_x)` of the dynamic part (dimensionless, in (0, 1)) at longitudinal
    /// speed `v_x` (m/s); `1 - w` is the kinematic part's.
    pub fn dynamic_weight(v_x: f64) -> f64 {
        0.5 * (1.0 + ((v_x - BLEND_SPEED_MPS) / BLEND_WIDTH_MPS).tanh())
    }

    /// Distance from the centre of mass to the front axle, m.
    pub fn l_f(&self) -> f64 {
        self.l_f
    }

    /// Distance from the centre of mass to the rear axle, m.
    pub fn l_r(&self) -> f64 {
        self.l_r
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Yaw moment of inertia, kg m².
    pub fn yaw_inertia(&self) -> f64 {
        self.i_z
    }

    /// Front and rear axle cornering stiffness, N/rad.
    pub fn cornering_stiffness(&self) -> (f64, f64) {
        (self.c_f, self.c_r)
    }

    /// Understeer gradient `K = m / L (l_r / C_f - l_f / C_r)`, rad/(m/s²) (positive:
    /// understeer). The steady-state yaw rate of the linear model is `v delta / (L + K v²)`.
    pub fn understeer_gradient(&self) -> f64 {
        self.mass / (self.l_f + self.l_r) * (self.l_r / self.c_f - self.l_f / self.c_r)
    }

    /// The configuration this bicycle was built from (for logging and replay).
    pub fn config(&self) -> VehicleConfig {
        VehicleConfig {
            name: None,
            model: ModelKind::DynamicBicycle,
            geometry: Geometry {
                l_f_m: self.l_f,
                l_r_m: self.l_r,
            },
            limits: self.limits,
            dynamics: Some(DynamicParams {
                mass_kg: self.mass,
                yaw_inertia_kgm2: self.i_z,
                cornering_stiffness_front_n_per_rad: self.c_f,
                cornering_stiffness_rear_n_per_rad: self.c_r,
            }),
            body: self.body,
            road: None,
        }
    }
}

impl VehicleModel for DynamicBicycle {
    const NX: usize = 6;
    const STATE_NAMES: &'static [&'static str] =
        &["x_m", "y_m", "psi_rad", "v_x_mps", "v_y_mps", "r_radps"];

    type Vector<S: Scalar> = [S; 6];

    #[inline(always)]
    fn vector<S: Scalar>(f: impl FnMut(usize) -> S) -> [S; 6] {
        std::array::from_fn(f)
    }

    #[inline(always)]
    fn dynamics<S: Scalar>(&self, z: &[S; 6], u: &[S; NU]) -> [S; 6] {
        let [_, _, psi, vx, vy, r] = *z;
        let [a, delta] = *u;
        let wheelbase = self.l_f + self.l_r;
        let (sp, cp) = psi.sin_cos();
        let xdot = vx * cp - vy * sp;
        let ydot = vx * sp + vy * cp;

        // Smooth weight of the dynamic part.
        let w = ((vx - BLEND_SPEED_MPS) / BLEND_WIDTH_MPS).tanh() * 0.5 + 0.5;
        let w_kin = -w + 1.0;

        // Dynamic bicycle, linear tyres.
        let v_s = (vx * vx + SLIP_SPEED_FLOOR_MPS * SLIP_SPEED_FLOOR_MPS).sqrt();
        let alpha_f = delta - ((vy + r * self.l_f) / v_s).atan();
        let alpha_r = -((vy - r * self.l_r) / v_s).atan();
        let f_yf = alpha_f * self.c_f;
        let f_yr = alpha_r * self.c_r;
        let (sd, cd) = delta.sin_cos();
        let vx_dot_dyn = r * vy - f_yf * sd / self.mass;
        let vy_dot_dyn = (f_yf * cd + f_yr) / self.mass - vx * r;
        let r_dot_dyn = (f_yf * cd * self.l_f - f_yr * self.l_r) / self.i_z;

        // Kinematic bicycle in the same states: relaxation to its lateral velocity and yaw rate.
        let kin = vx * delta.tan() / wheelbase;
        let vy_dot_kin = (kin * self.l_r - vy) / RELAXATION_TIME_S;
        let r_dot_kin = (kin - r) / RELAXATION_TIME_S;

        [
            xdot,
            ydot,
            r,
            a + w * vx_dot_dyn,
            w * vy_dot_dyn + w_kin * vy_dot_kin,
            w * r_dot_dyn + w_kin * r_dot_kin,
        ]
    }

    /// Lateral acceleration of the centre of mass in the body frame, m/s²: `vydot + v_x r`
    /// (with the blended `vydot`, so below the blend speed it tends to the kinematic
    /// bicycle's `v_x r_kin` once the relaxation has settled).
    #[inline(always)]
    fn lateral_accel<S: Scalar>(&self, z: &[S; 6], u: &[S; NU]) -> S {
        let zdot = self.dynamics(z, u);
        zdot[4] + z[3] * z[5]
    }

    fn state_bounds(&self) -> ([f64; 6], [f64; 6]) {
        let inf = f64::INFINITY;
        (
            [-inf, -inf, -inf, self.limits.speed_min_mps, -inf, -inf],
            [inf, inf, inf, self.limits.speed_max_mps, inf, inf],
        )
    }

    fn limits(&self) -> &Limits {
        &self.limits
    }

    fn body(&self) -> Option<&Body> {
        self.body.as_ref()
    }

    /// `v_x`, index 3.
    fn forward_speed_index(&self) -> Option<usize> {
        Some(3)
    }

    fn model_state(&self, state: &State) -> [f64; 6] {
        [state.x, state.y, state.psi, state.v, 0.0, 0.0]
    }

    #[inline(always)]
    fn api_array<S: Scalar>(&self, z: &[S; 6]) -> [S; 4] {
        [z[0], z[1], z[2], z[3]]
    }
}
