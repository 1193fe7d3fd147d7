//! The plain data types of the API: state, control, corridor sample.

use crate::error::ApiError;

/// The vehicle state `z = [x, y, psi, v]` that higher-level software sees.
///
/// - `x`, `y`: position of the vehicle's reference point (its centre of mass), m.
/// - `psi`: heading (yaw), rad, counter-clockwise from the world `x` axis.
/// - `v`: speed of the reference point, m/s (non-negative for a car driving forwards).
///
/// This order is the one used everywhere in the project (arrays, NLP variables, CSV columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// Position along the world `x` axis, m.
    pub x: f64,
    /// Position along the world `y` axis, m.
    pub y: f64,
    /// Heading, rad, counter-clockwise from the world `x` axis.
    pub psi: f64,
    /// Speed, m/s.
    pub v: f64,
}

impl State {
    /// Number of state variables (4).
    pub const DIM: usize = 4;

    /// A state from its four components (m, m, rad, m/s).
    pub const fn new(x: f64, y: f64, psi: f64, v: f64) -> Self {
        Self { x, y, psi, v }
    }

    /// The state as `[x, y, psi, v]`.
    pub const fn to_array(&self) -> [f64; 4] {
        [self.x, self.y, self.psi, self.v]
    }

    /// A state from `[x, y, psi, v]`.
    pub const fn from_array(z: [f64; 4]) -> Self {
        Self::new(z[0], z[1], z[2], z[3])
    }

    /// Checks that every component is finite.
    ///
    /// # Errors
    /// [`ApiError::NonFiniteState`] naming the first offending field.
    pub fn validate(&self) -> Result<(), ApiError> {
        for (field, value) in [
            ("x", self.x),
            ("y", self.y),
            ("psi", self.psi),
            ("v", self.v),
        ] {
            if !value.is_finite() {
                return Err(ApiError::NonFiniteState { field, value });
            }
        }
        Ok(())
    }
}

/// The control `u = [a, delta_f]` the planner applies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Control {
    /// Longitudinal acceleration `a`, m/s² (negative is braking).
    pub accel: f64,
    /// Front-wheel steering angle `delta_f`, rad, positive turns left (counter-clockwise).
    pub steer: f64,
}

impl Control {
    /// Number of control variables (2).
    pub const DIM: usize = 2;

    /// A control from acceleration (m/s²) and steering angle (rad).
    pub const fn new(accel: f64, steer: f64) -> Self {
        Self { accel, steer }
    }

    /// The control as `[a, delta_f]`.
    pub const fn to_array(&self) -> [f64; 2] {
        [self.accel, self.steer]
    }
}

/// One answer of `driveable_corridor(x, y, s)`: the paper's `(x_c, y_c, psi_c, d_l, d_r)`.
///
/// The centre point is where a reasonable driver would aim, not necessarily the geometric
/// centre of the road (paper Fig. 3): `left` and `right` may differ.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CorridorSample {
    /// `x_c`: centre point, m.
    pub center_x: f64,
    /// `y_c`: centre point, m.
    pub center_y: f64,
    /// `psi_c`: direction of travel along the centre line at the centre point, rad.
    pub heading: f64,
    /// `d_l`: distance from the centre point to the left boundary, m (≥ 0).
    pub left: f64,
    /// `d_r`: distance from the centre point to the right boundary, m (≥ 0).
    pub right: f64,
}

/// A half-plane `ax * x + ay * y <= b` on the vehicle's position (m).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HalfPlane {
    /// Coefficient of `x`.
    pub ax: f64,
    /// Coefficient of `y`.
    pub ay: f64,
    /// Right-hand side, m (when `(ax, ay)` is a unit vector).
    pub b: f64,
}

impl HalfPlane {
    /// The half-plane "at least `gap` (m) behind the point `(x, y)` (m) along `heading`
    /// (rad)": `cos(h) (x' - x) + sin(h) (y' - y) + gap <= 0`.
    pub fn ahead_of(x: f64, y: f64, heading: f64, gap: f64) -> Self {
        let (s, c) = heading.sin_cos();
        Self {
            ax: c,
            ay: s,
            b: c * x + s * y - gap,
        }
    }

    /// `ax * x + ay * y - b`: non-positive inside the half-plane.
    pub fn residual(&self, x: f64, y: f64) -> f64 {
        self.ax * x + self.ay * y - self.b
    }
}

/// A circle on the plane: centre `(center_x, center_y)` and radius, m.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Circle {
    /// Centre, m.
    pub center_x: f64,
    /// Centre, m.
    pub center_y: f64,
    /// Radius, m.
    pub radius: f64,
}

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl CorridorSample {
    /// A sample from centre point (m), heading (rad) and the left/right distances (m).
    pub const fn new(center_x: f64, center_y: f64, heading: f64, left: f64, right: f64) -> Self {
        Self {
            center_x,
            center_y,
            heading,
            left,
            right,
        }
    }

    /// Unit normal pointing to the left of the heading: `(-sin psi_c, cos psi_c)`.
    pub fn left_normal(&self) -> (f64, f64) {
        let (s, c) = self.heading.sin_cos();
        (-s, c)
    }

    /// Signed lateral offset of `(x, y)` from the centre point along the left normal, m
    /// (positive to the left).
    pub fn lateral_offset(&self, x: f64, y: f64) -> f64 {
        let (nx, ny) = self.left_normal();
        nx * (x - self.center_x) + ny * (y - self.center_y)
    }

    /// The two boundary lines of this sample as half-planes `[left, right]` (paper Fig. 8):
    /// lines parallel to the centre heading, offset by `left` and `right` along the normal.
    /// A point is inside the corridor at this sample when both residuals are `<= 0`.
    pub fn boundaries(&self) -> [HalfPlane; 2] {
        let (nx, ny) = self.left_normal();
        let nc = nx * self.center_x + ny * self.center_y;
        [
            HalfPlane {
                ax: nx,
                ay: ny,
                b: nc + self.left,
            },
            HalfPlane {
                ax: -nx,
                ay: -ny,
                b: -nc + self.right,
            },
        ]
    }

    /// Checks the sample that higher-level software returned for horizon step `k`:
    /// all numbers finite, `left >= 0`, `right >= 0`, `left + right > 0`.
    ///
    /// # Errors
    /// [`ApiError::NonFiniteCorridor`], [`ApiError::NegativeCorridorWidth`] or
    /// [`ApiError::EmptyCorridor`], each naming `k` and the value.
    pub fn validate(&self, k: usize) -> Result<(), ApiError> {
        for (field, value) in [
            ("center_x", self.center_x),
            ("center_y", self.center_y),
            ("heading", self.heading),
            ("left", self.left),
            ("right", self.right),
        ] {
            if !value.is_finite() {
                return Err(ApiError::NonFiniteCorridor { k, field, value });
            }
        }
        for (side, value) in [("left", self.left), ("right", self.right)] {
            if value < 0.0 {
                return Err(ApiError::NegativeCorridorWidth { k, side, value });
            }
        }
        if self.left + self.right <= 0.0 {
            return Err(ApiError::EmptyCorridor {
                k,
                left: self.left,
                right: self.right,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries_contain_exactly_the_strip() {
        // Road heading north-east, centre at (1, 2), 1 m to the left, 3 m to the right.
        let c = CorridorSample::new(1.0, 2.0, std::f64::consts::FRAC_PI_4, 1.0, 3.0);
        let [l, r] = c.boundaries();
        let (nx, ny) = c.left_normal();
        for (offset, inside) in [
            (0.0, true),
            (0.99, true),
            (1.01, false),
            (-2.99, true),
            (-3.01, false),
        ] {
            let (x, y) = (1.0 + offset * nx + 5.0, 2.0 + offset * ny + 5.0); // +5 m along the road
            let ok = l.residual(x, y) <= 0.0 && r.residual(x, y) <= 0.0;
            assert_eq!(ok, inside, "offset {offset}");
            assert!((c.lateral_offset(x, y) - offset).abs() < 1e-12);
        }
    }

    #[test]
    fn validation_names_step_and_value() {
        let bad = CorridorSample::new(0.0, f64::NAN, 0.0, 1.0, 1.0);
        let msg = bad.validate(7).unwrap_err().to_string();
        assert!(msg.contains("step 7") && msg.contains("center_y"), "{msg}");
        let neg = CorridorSample::new(0.0, 0.0, 0.0, -0.5, 1.0);
        assert!(matches!(
            neg.validate(3),
            Err(ApiError::NegativeCorridorWidth { k: 3, .. })
        ));
        let empty = CorridorSample::new(0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(matches!(
            empty.validate(1),
            Err(ApiError::EmptyCorridor { k: 1, .. })
        ));
        assert!(State::new(0.0, 0.0, f64::INFINITY, 1.0).validate().is_err());
    }
}
