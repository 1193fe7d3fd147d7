//! The three callables of the paper's section IV, as traits.
//!
//! Each trait is implemented for closures of the matching signature, so
//! `|x, y, k| 10.0` is a [`DesiredSpeed`]; user structs implement the traits directly.

use crate::{Constraint, CorridorSample, State};

/// `desired_speed(x, y, k) -> v_des,k` (paper IV-A).
///
/// An estimate of the speed to drive at, in m/s, at position `(x, y)` (m) and horizon step
/// `k` (1-based). The planner may deviate from it when that improves other objectives.
/// Providing both position and step lets it describe moving traffic.
pub trait DesiredSpeed {
    /// The desired speed at `(x, y)` and horizon step `k`, m/s.
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64;
}

impl<F> DesiredSpeed for F
where
    F: Fn(f64, f64, usize) -> f64,
{
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64 {
        self(x, y, k)
    }
}

/// `driveable_corridor(x, y, s) -> (x_c, y_c, psi_c, d_l, d_r)` (paper IV-B).
///
/// Given the vehicle's position `(x, y)` (m) and an offset `s` (m) along the road, returns the
/// centre point a distance `s` ahead, the centre line's heading there, and the distances to
/// the left and right boundaries. The corridor may be narrower than the road (an obstacle
/// encroaching on it reduces it). A planner may call it more than once per horizon step (the
/// corridor planner, keeping a vehicle's body in place, also asks where its front and rear
/// bumper are), so it should be a pure function of its arguments.
pub trait DriveableCorridor {
    /// The corridor sample a distance `s` (m) ahead of `(x, y)`.
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample;
}

impl<F> DriveableCorridor for F
where
    F: Fn(f64, f64, f64) -> CorridorSample,
{
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample {
        self(x, y, s)
    }
}

/// `constraint_generator(z, k) -> g` (paper IV-C).
///
/// Given a state estimate `z` for horizon step `k` (1-based; the planner passes its guess of
/// the state at that step), returns the inequalities `g(z_k) <= 0` that must hold at step `k`.
/// They may be nonlinear and nonconvex; they are data ([`Constraint`]) so that the planner
/// differentiates them exactly.
pub trait ConstraintGenerator {
    /// The constraints at horizon step `k`, near the state estimate `z`.
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint>;
}

impl<F> ConstraintGenerator for F
where
    F: Fn(&State, usize) -> Vec<Constraint>,
{
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        self(z, k)
    }
}

/// A constraint generator that never constrains anything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoConstraints;

impl ConstraintGenerator for NoConstraints {
    fn constraint_generator(&self, _z: &State, _k: usize) -> Vec<Constraint> {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Road;
    impl DriveableCorridor for Road {
        fn driveable_corridor(&self, x: f64, _y: f64, s: f64) -> CorridorSample {
            CorridorSample::new(x + s, 0.0, 0.0, 2.0, 2.0)
        }
    }

    fn takes_all(
        v: &dyn DesiredSpeed,
        c: &dyn DriveableCorridor,
        g: &dyn ConstraintGenerator,
    ) -> (f64, f64, usize) {
        let z = State::new(1.0, 0.0, 0.0, 3.0);
        (
            v.desired_speed(z.x, z.y, 1),
            c.driveable_corridor(z.x, z.y, 2.0).center_x,
            g.constraint_generator(&z, 1).len(),
        )
    }

    #[test]
    fn closures_and_structs_are_callables() {
        let speed = |_x: f64, _y: f64, k: usize| 10.0 + k as f64;
        let gen = |_z: &State, _k: usize| vec![Constraint::keep_out_circle(5.0, 0.0, 1.0)];
        assert_eq!(takes_all(&speed, &Road, &gen), (11.0, 3.0, 1));
        assert_eq!(takes_all(&speed, &Road, &NoConstraints).2, 0);
    }
}
