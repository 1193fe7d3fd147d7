//! Discretisation: one RK4 step per `dt` for the planner, and a plant integrator (RK4 with
//! substeps) for simulation.

use crate::config::ConfigError;
use crate::model::{VehicleModel, NU};
use crate::Scalar;
use corridor_api::Control;

/// One classical Runge–Kutta (RK4) step of length `dt` (s) with the control held constant:
/// `z_{k+1} = F(z_k, u_k)`. Generic over the scalar type like the dynamics, so the planner
/// differentiates the discrete dynamics exactly.
#[inline(always)]
pub fn rk4_step<M: VehicleModel, S: Scalar>(
    model: &M,
    z: &M::Vector<S>,
    u: &[S; NU],
    dt: f64,
) -> M::Vector<S> {
    let half = 0.5 * dt;
    let k1 = model.dynamics(z, u);
    let k2 = model.dynamics(&euler::<M, S>(z, &k1, half), u);
    let k3 = model.dynamics(&euler::<M, S>(z, &k2, half), u);
    let k4 = model.dynamics(&euler::<M, S>(z, &k3, dt), u);
    let sixth = dt / 6.0;
    let mut out = *z;
    let ks = k1
        .as_ref()
        .iter()
        .zip(k2.as_ref())
        .zip(k3.as_ref())
        .zip(k4.as_ref());
    for (o, (((&a, &b), &c), &d)) in out.as_mut().iter_mut().zip(ks) {
        *o = *o + (a + (b + c) * 2.0 + d) * sixth;
    }
    out
}

/// `z + h k`, formed in place on a copy of `z` rather than through `M::vector(|i| ...)`:
/// `std::array::from_fn` did not inline its closure for the transcription's second-order
/// dual numbers, and every call copied them through `memcpy` (as did a closure here).
#[inline(always)]
fn euler<M: VehicleModel, S: Scalar>(z: &M::Vector<S>, k: &M::Vector<S>, h: f64) -> M::Vector<S> {
    let mut out = *z;
    for (o, &ki) in out.as_mut().iter_mut().zip(k.as_ref()) {
        *o = *o + ki * h;
    }
    out
}

/// The simulated vehicle: integrates the model with RK4 over `substeps` equal substeps per
/// call, with the control held constant and saturated at the vehicle's limits (an actuator
/// cannot exceed them).
#[derive(Clone, Debug)]
pub struct Plant<M: VehicleModel> {
    model: M,
    substeps: usize,
}

impl<M: VehicleModel> Plant<M> {
    /// A plant integrating `model` with `substeps` RK4 substeps per step.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] (key `substeps`) if `substeps` is 0.
    pub fn new(model: M, substeps: usize) -> Result<Self, ConfigError> {
        if substeps == 0 {
            return Err(ConfigError::OutOfRange {
                key: "substeps".into(),
                value: 0.0,
                requirement: "must be at least 1".into(),
            });
        }
        Ok(Self { model, substeps })
    }

    /// The model being integrated.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Number of RK4 substeps per step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The state `dt` seconds after `z` under control `u` (saturated at the limits).
    /// A non-positive or non-finite `dt` returns `z` unchanged.
    pub fn step(&self, z: &M::Vector<f64>, u: &Control, dt: f64) -> M::Vector<f64> {
        if !(dt.is_finite() && dt > 0.0) {
            return *z;
        }
        let u = self.model.limits().clamp_control(u).to_array();
        let h = dt / self.substeps as f64;
        let mut z = *z;
        let speed = self.model.forward_speed_index().filter(|&i| i < M::NX);
        for _ in 0..self.substeps {
            z = rk4_step(&self.model, &z, &u, h);
            if let Some(i) = speed {
                let v = &mut z.as_mut()[i];
                *v = v.max(0.0);
            }
        }
        z
    }
}
