//! Constraints `g(z_k) <= 0` returned by `constraint_generator`, and ready-made ones.

use crate::error::{ApiError, ExprError};
use crate::expr::{Expr, PostfixOp};
use crate::types::{Circle, HalfPlane};
use crate::State;

/// What a constraint is, with its geometry where the planner can use it: the planner reads a
/// keep-out circle's centre and radius (to start guesses on either side of it) and a
/// half-plane's coefficients (to find where it blocks the corridor) from here, never by
/// evaluating the expression. Set by [`Constraint`]'s constructors, consistent with its `g`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstraintKind {
    /// A linear inequality on the position.
    HalfPlane(HalfPlane),
    /// Stay out of a circle (nonconvex).
    KeepOutCircle(Circle),
    /// Stay behind a stop line through `(line_x, line_y)` (m), perpendicular to `heading` (rad).
    StopLine {
        /// A point of the line, m.
        line_x: f64,
        /// A point of the line, m.
        line_y: f64,
        /// Direction of travel the line is perpendicular to, rad.
        heading: f64,
    },
    /// Keep at least `gap` (m) behind a vehicle at `(lead_x, lead_y)` (m) travelling along
    /// `heading` (rad).
    MinGapBehind {
        /// The lead vehicle's position, m.
        lead_x: f64,
        /// The lead vehicle's position, m.
        lead_y: f64,
        /// The lead vehicle's direction of travel, rad.
        heading: f64,
        /// Minimum distance, m.
        gap: f64,
    },
    /// Anything else a user wrote: the planner knows only its expression.
    Custom,
}

impl ConstraintKind {
    /// The half-plane `ax x + ay y <= b` on the position that the constraint is, for
    /// [`HalfPlane`](ConstraintKind::HalfPlane), [`StopLine`](ConstraintKind::StopLine) and
    /// [`MinGapBehind`](ConstraintKind::MinGapBehind); `None` otherwise.
    pub fn half_plane(&self) -> Option<HalfPlane> {
        match *self {
            ConstraintKind::HalfPlane(h) => Some(h),
            ConstraintKind::StopLine {
                line_x,
                line_y,
                heading,
            } => Some(HalfPlane::ahead_of(line_x, line_y, heading, 0.0)),
            ConstraintKind::MinGapBehind {
                lead_x,
                lead_y,
                heading,
                gap,
            } => Some(HalfPlane::ahead_of(lead_x, lead_y, heading, gap)),
            ConstraintKind::KeepOutCircle(_) | ConstraintKind::Custom => None,
        }
    }

    /// The keep-out circle, for [`KeepOutCircle`](ConstraintKind::KeepOutCircle).
    pub fn circle(&self) -> Option<Circle> {
        match *self {
            ConstraintKind::KeepOutCircle(c) => Some(c),
            _ => None,
        }
    }

    /// A short name: `half_plane`, `keep_out_circle`, `stop_line`, `min_gap_behind`, `custom`.
    pub fn name(&self) -> &'static str {
        match self {
            ConstraintKind::HalfPlane(_) => "half_plane",
            ConstraintKind::KeepOutCircle(_) => "keep_out_circle",
            ConstraintKind::StopLine { .. } => "stop_line",
            ConstraintKind::MinGapBehind { .. } => "min_gap_behind",
            ConstraintKind::Custom => "custom",
        }
    }
}

/// One inequality `g(x, y, psi, v) <= 0` on the state at one horizon step.
///
/// Built by its constructors, which keep the expression and the [`ConstraintKind`]'s geometry
/// consistent. As JSON (feature `serde`) it is the kind and its numbers, e.g.
/// `{"kind": "stop_line", "line_x": 40, "line_y": 0, "heading": 0}`, or
/// `{"kind": "custom", "g": ...}` with the expression.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(from = "repr::ConstraintRepr", into = "repr::ConstraintRepr")
)]
pub struct Constraint {
    g: Expr,
    kind: ConstraintKind,
}

impl Constraint {
    /// A user constraint `g(z) <= 0`.
    pub fn custom(g: Expr) -> Self {
        Self {
            g,
            kind: ConstraintKind::Custom,
        }
    }

    /// The half-plane `ax * x + ay * y <= b`.
    pub fn half_plane(ax: f64, ay: f64, b: f64) -> Self {
        Self {
            g: ax * Expr::x() + ay * Expr::y() - b,
            kind: ConstraintKind::HalfPlane(HalfPlane { ax, ay, b }),
        }
    }

    /// Stay out of the circle of radius `radius` (m) around `(center_x, center_y)` (m):
    /// `(x - x_o)^2 + (y - y_o)^2 >= r^2`, i.e. `g = r^2 - (x - x_o)^2 - (y - y_o)^2 <= 0`.
    /// (The paper's Fig. 6 prints `>= r`, a typo.)
    pub fn keep_out_circle(center_x: f64, center_y: f64, radius: f64) -> Self {
        let g = radius * radius - (Expr::x() - center_x).powi(2) - (Expr::y() - center_y).powi(2);
        Self {
            g,
            kind: ConstraintKind::KeepOutCircle(Circle {
                center_x,
                center_y,
                radius,
            }),
        }
    }

    /// Stay behind the stop line through `(line_x, line_y)` (m), perpendicular to the direction
    /// of travel `heading` (rad): `cos(h) (x - x_s) + sin(h) (y - y_s) <= 0` (paper Fig. 4).
    pub fn stop_line(line_x: f64, line_y: f64, heading: f64) -> Self {
        let (s, c) = heading.sin_cos();
        Self {
            g: c * (Expr::x() - line_x) + s * (Expr::y() - line_y),
            kind: ConstraintKind::StopLine {
                line_x,
                line_y,
                heading,
            },
        }
    }

    /// Stay at least `gap` (m) behind a vehicle at `(lead_x, lead_y)` (m) travelling along
    /// `heading` (rad): `cos(h) (x - x_l) + sin(h) (y - y_l) + gap <= 0` (paper Fig. 5). For a
    /// moving vehicle, give its predicted position at the step the constraint is for.
    pub fn min_gap_behind(lead_x: f64, lead_y: f64, heading: f64, gap: f64) -> Self {
        let (s, c) = heading.sin_cos();
        let g = c * (Expr::x() - lead_x) + s * (Expr::y() - lead_y) + gap;
        Self {
            g,
            kind: ConstraintKind::MinGapBehind {
                lead_x,
                lead_y,
                heading,
                gap,
            },
        }
    }

    /// The function `g`; the constraint holds where `g <= 0`.
    pub fn g(&self) -> &Expr {
        &self.g
    }

    /// What the constraint is, with its geometry.
    pub fn kind(&self) -> &ConstraintKind {
        &self.kind
    }

    /// `g(z)`: non-positive when the constraint holds. NaN for an invalid expression.
    pub fn evaluate(&self, z: &State) -> f64 {
        self.g.evaluate(z)
    }

    /// Checks the constraint returned as number `index` for step `k`.
    ///
    /// # Errors
    /// [`ApiError::Constraint`] naming `k`, `index` and what is wrong.
    pub fn validate(&self, k: usize, index: usize) -> Result<(), ApiError> {
        self.g
            .validate()
            .map_err(|source| ApiError::Constraint { k, index, source })
    }

    /// Checks the constraint and that it evaluates to a finite number at `z`; returns its
    /// postfix program (see [`Expr::postfix`]).
    ///
    /// # Errors
    /// [`ApiError::Constraint`] naming `k`, `index` and what is wrong.
    pub fn compile_at(
        &self,
        z: &State,
        k: usize,
        index: usize,
    ) -> Result<Vec<PostfixOp>, ApiError> {
        let wrap = |source| ApiError::Constraint { k, index, source };
        let ops = self.g.postfix().map_err(wrap)?;
        let value = crate::expr::evaluate_postfix(&ops, z);
        if !value.is_finite() {
            return Err(wrap(ExprError::NonFiniteValue {
                value,
                x: z.x,
                y: z.y,
                psi: z.psi,
                v: z.v,
            }));
        }
        Ok(ops)
    }
}

#[cfg(feature = "serde")]
mod repr {
    use super::{Constraint, ConstraintKind};
    use crate::expr::Expr;
    use crate::types::{Circle, HalfPlane};

    /// The JSON form of a [`Constraint`]: its kind and numbers, the expression only for a
    /// custom one (the others' expressions follow from their numbers).
    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
    pub(super) enum ConstraintRepr {
        HalfPlane {
            ax: f64,
            ay: f64,
            b: f64,
        },
        KeepOutCircle {
            center_x: f64,
            center_y: f64,
            radius: f64,
        },
        StopLine {
            line_x: f64,
            line_y: f64,
            heading: f64,
        },
        MinGapBehind {
            lead_x: f64,
            lead_y: f64,
            heading: f64,
            gap: f64,
        },
        Custom {
            g: Expr,
        },
    }

    impl From<ConstraintRepr> for Constraint {
        fn from(r: ConstraintRepr) -> Self {
            match r {
                ConstraintRepr::HalfPlane { ax, ay, b } => Constraint::half_plane(ax, ay, b),
                ConstraintRepr::KeepOutCircle {
                    center_x,
                    center_y,
                    radius,
                } => Constraint::keep_out_circle(center_x, center_y, radius),
                ConstraintRepr::StopLine {
                    line_x,
                    line_y,
                    heading,
                } => Constraint::stop_line(line_x, line_y, heading),
                ConstraintRepr::MinGapBehind {
                    lead_x,
                    lead_y,
                    heading,
                    gap,
                } => Constraint::min_gap_behind(lead_x, lead_y, heading, gap),
                ConstraintRepr::Custom { g } => Constraint::custom(g),
            }
        }
    }

    impl From<Constraint> for ConstraintRepr {
        fn from(c: Constraint) -> Self {
            match c.kind {
                ConstraintKind::HalfPlane(HalfPlane { ax, ay, b }) => {
                    ConstraintRepr::HalfPlane { ax, ay, b }
                }
                ConstraintKind::KeepOutCircle(Circle {
                    center_x,
                    center_y,
                    radius,
                }) => ConstraintRepr::KeepOutCircle {
                    center_x,
                    center_y,
                    radius,
                },
                ConstraintKind::StopLine {
                    line_x,
                    line_y,
                    heading,
                } => ConstraintRepr::StopLine {
                    line_x,
                    line_y,
                    heading,
                },
                ConstraintKind::MinGapBehind {
                    lead_x,
                    lead_y,
                    heading,
                    gap,
                } => ConstraintRepr::MinGapBehind {
                    lead_x,
                    lead_y,
                    heading,
                    gap,
                },
                ConstraintKind::Custom => ConstraintRepr::Custom { g: c.g },
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_made_constraints_mean_what_they_say() {
        let circle = Constraint::keep_out_circle(10.0, 1.0, 2.0);
        assert!(circle.evaluate(&State::new(10.0, 1.5, 0.0, 0.0)) > 0.0); // inside: violated
        assert!(circle.evaluate(&State::new(10.0, 3.5, 0.0, 0.0)) < 0.0);
        assert!((circle.evaluate(&State::new(12.0, 1.0, 0.0, 0.0))).abs() < 1e-12); // on the circle
        let stop = Constraint::stop_line(40.0, 0.0, 0.0);
        assert!(stop.evaluate(&State::new(39.0, 0.0, 0.0, 0.0)) < 0.0);
        assert!(stop.evaluate(&State::new(40.5, 0.0, 0.0, 0.0)) > 0.0);
        // Road heading north: a lead car at y = 20, keep 5 m.
        let gap = Constraint::min_gap_behind(0.0, 20.0, std::f64::consts::FRAC_PI_2, 5.0);
        assert!(gap.evaluate(&State::new(0.0, 14.9, 0.0, 0.0)) < 0.0);
        assert!(gap.evaluate(&State::new(0.0, 15.1, 0.0, 0.0)) > 0.0);
        let hp = Constraint::half_plane(0.0, 1.0, 2.0);
        assert!(hp.evaluate(&State::new(0.0, 1.0, 0.0, 0.0)) < 0.0);
    }

    #[test]
    fn the_kinds_geometry_is_the_expressions() {
        // At random points, the half-plane of each linear kind has the expression's value
        // (its coefficients are unit normals here, so the residual is g itself).
        let cases = [
            Constraint::stop_line(40.0, -3.0, 0.7),
            Constraint::min_gap_behind(12.0, 5.0, -2.1, 8.0),
            Constraint::half_plane(0.6, -0.8, 1.5),
        ];
        for c in &cases {
            let h = c.kind().half_plane().expect("linear kind");
            for (x, y) in [(0.0, 0.0), (41.0, -2.0), (-7.5, 13.0)] {
                let z = State::new(x, y, 0.3, 4.0);
                assert!((h.residual(x, y) - c.evaluate(&z)).abs() < 1e-12);
            }
        }
        let circle = Constraint::keep_out_circle(10.0, 1.0, 2.0);
        let g = circle.kind().circle().expect("a circle");
        assert_eq!((g.center_x, g.center_y, g.radius), (10.0, 1.0, 2.0));
        assert!(circle.kind().half_plane().is_none());
        assert_eq!(
            Constraint::custom(Expr::v()).kind(),
            &ConstraintKind::Custom
        );
    }

    #[test]
    fn compile_refuses_non_finite_values_with_step_and_index() {
        let c = Constraint::custom(Expr::x().ln());
        let err = c
            .compile_at(&State::new(-1.0, 0.0, 0.0, 0.0), 4, 2)
            .unwrap_err();
        assert!(matches!(
            err,
            ApiError::Constraint {
                k: 4,
                index: 2,
                source: ExprError::NonFiniteValue { .. }
            }
        ));
        assert!(c.compile_at(&State::new(1.0, 0.0, 0.0, 0.0), 4, 2).is_ok());
    }
}
