//! Conversions between the API's [`State`] and [`Control`] and `nalgebra`'s vectors, for
//! robotics stacks that keep states as `nalgebra` vectors. Available with feature `nalgebra`
//! (off by default).
//! The order is the API's everywhere: `[x, y, psi, v]` and `[accel, steer]`.
//!
//! ```
//! use corridor_api::{Control, State};
//! use nalgebra::{Vector2, Vector4};
//!
//! let z = State::new(1.0, 2.0, 0.1, 10.0);
//! let v: Vector4<f64> = z.into();
//! assert_eq!(v, Vector4::new(1.0, 2.0, 0.1, 10.0));
//! assert_eq!(State::from(v), z);
//!
//! let u: Vector2<f64> = Control::new(-0.5, 0.02).into();
//! assert_eq!(Control::from(u), Control::new(-0.5, 0.02));
//! ```

use crate::{Control, State};
use ::nalgebra::{Vector2, Vector4};

impl From<State> for Vector4<f64> {
    /// `[x, y, psi, v]`.
    fn from(z: State) -> Self {
        Vector4::new(z.x, z.y, z.psi, z.v)
    }
}

impl From<Vector4<f64>> for State {
    /// From `[x, y, psi, v]` (m, m, rad, m/s).
    fn from(v: Vector4<f64>) -> Self {
        State::new(v[0], v[1], v[2], v[3])
    }
}

impl From<Control> for Vector2<f64> {
    /// `[accel, steer]`.
    fn from(u: Control) -> Self {
        Vector2::new(u.accel, u.steer)
    }
}

impl From<Vector2<f64>> for Control {
    /// From `[accel, steer]` (m/s², rad).
    fn from(v: Vector2<f64>) -> Self {
        Control::new(v[0], v[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_keep_every_component_in_the_api_order() {
        let z = State::new(-3.5, 7.25, -1.0, 0.5);
        let v = Vector4::from(z);
        assert_eq!(v.as_slice(), &z.to_array());
        assert_eq!(State::from(v), z);
        let u = Control::new(2.0, -0.3);
        let w = Vector2::from(u);
        assert_eq!(w.as_slice(), &u.to_array());
        assert_eq!(Control::from(w), u);
    }
}
