//! The vehicle body's outline, for the planner's footprint (the layer that knows the vehicle).

use crate::config::{ConfigError, Geometry};
use serde::{Deserialize, Serialize};

/// Largest body dimension accepted, m: beyond any road vehicle (a road train is ~53 m), so a
/// larger value is a unit mistake.
pub const MAX_BODY_DIMENSION_M: f64 = 60.0;

/// The body's outline: a rectangle aligned with the heading, measured from the model's
/// reference point (the position the model's state gives: the centre of mass for both
/// bicycles). Keep-out circles and corridor boundaries apply to the whole rectangle once the
/// planner uses it; until then it is the vehicle's description.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Overall width, m (> 0, mirrors folded).
    pub width_m: f64,
    /// From the reference point forward to the front bumper, m (≥ `geometry.l_f_m`: the
    /// front axle is inside the body).
    pub front_m: f64,
    /// From the reference point back to the rear bumper, m (≥ `geometry.l_r_m`).
    pub rear_m: f64,
}

/// `v` for a message: plainly when it reads well, else with three digits and an exponent
/// (never a 300-digit number).
fn short(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:.3e}")
    }
}

/// One circle of a [`Body::covering_circles`] cover.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyCircle {
    /// Centre's distance ahead of the reference point along the heading, m (negative
    /// behind it).
    pub offset_m: f64,
    /// Radius, m.
    pub radius_m: f64,
}

impl Body {
    /// The paper car's outline (ours, the paper gives none; [`crate::PAPER_CAR_TOML`]): a
    /// mid-size sedan's width and overhangs on the paper's axle positions.
    pub const PAPER_CAR: Body = Body {
        width_m: 1.85,
        front_m: 3.57,
        rear_m: 3.10,
    };

    /// Overall length, m.
    pub fn length_m(&self) -> f64 {
        self.front_m + self.rear_m
    }

    /// The corners `(forward, left)` in the body frame, m: front left, front right, rear
    /// left, rear right.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (f, r, w) = (self.front_m, self.rear_m, 0.5 * self.width_m);
        [[f, w], [f, -w], [-r, w], [-r, -w]]
    }

    /// The corners `(x, y)` in the world frame (m; order of [`Body::corners`]) with the
    /// reference point at `(x, y)` (m) and heading `psi` (rad).
    pub fn corners_at(&self, x: f64, y: f64, psi: f64) -> [(f64, f64); 4] {
        let (s, c) = psi.sin_cos();
        self.corners()
            .map(|[f, l]| (x + c * f - s * l, y + s * f + c * l))
    }

    /// `count` equal circles centred on the body's axis whose union covers the rectangle:
    /// the body cut into `count` equal lengths, each covered by the circle through its
    /// corners (radius `sqrt((L / 2n)² + (W / 2)²)`). More circles overestimate the body
    /// less: with 3 circles a 4.8 × 1.85 m car sticks out by at most 0.33 m sideways.
    /// `count` is at least 1.
    pub fn covering_circles(&self, count: usize) -> Vec<BodyCircle> {
        let n = count.max(1);
        let piece = self.length_m() / n as f64;
        let radius_m = (0.25 * piece * piece + 0.25 * self.width_m * self.width_m).sqrt();
        (0..n)
            .map(|i| BodyCircle {
                offset_m: -self.rear_m + (i as f64 + 0.5) * piece,
                radius_m,
            })
            .collect()
    }

    /// `body` checked against axles `l_f_m`, `l_r_m` (m) from the reference point; `None`
    /// passes.
    ///
    /// # Errors
    /// As [`Body::validate`].
    pub fn checked(
        body: Option<Body>,
        l_f_m: f64,
        l_r_m: f64,
    ) -> Result<Option<Body>, ConfigError> {
        if let Some(b) = &body {
            b.validate(&Geometry { l_f_m, l_r_m })?;
        }
        Ok(body)
    }

    /// Checks each dimension, and that both axles of `geometry` are inside the body.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key.
    pub fn validate(&self, geometry: &Geometry) -> Result<(), ConfigError> {
        for (key, value, axle) in [
            ("body.width_m", self.width_m, None),
            (
                "body.front_m",
                self.front_m,
                Some(("geometry.l_f_m", geometry.l_f_m)),
            ),
            (
                "body.rear_m",
                self.rear_m,
                Some(("geometry.l_r_m", geometry.l_r_m)),
            ),
        ] {
            let bad = |requirement: String| ConfigError::OutOfRange {
                key: key.into(),
                value,
                requirement,
            };
            if !(value.is_finite() && value > 0.0 && value <= MAX_BODY_DIMENSION_M) {
                return Err(bad(format!("must be in (0, {MAX_BODY_DIMENSION_M}] m")));
            }
            if let Some((axle_key, axle)) = axle {
                if value < axle {
                    return Err(bad(format!(
                        "must reach at least the axle ({axle_key} = {} m)",
                        short(axle)
                    )));
                }
            }
        }
        Ok(())
    }
}
