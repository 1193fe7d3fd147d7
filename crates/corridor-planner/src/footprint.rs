//! The vehicle's footprint in each MPC problem: which part of the vehicle the corridor rows
//! and the constraints of higher-level software keep in place.
//!
//! Higher-level software describes the world without knowing the vehicle (the paper's API): a
//! keep-out circle is the obstacle's own size, a stop line is the line, a gap is measured from
//! the lead vehicle's rear. The planner, which alone knows the vehicle, turns each into rows on
//! its body ([`Footprint::Body`]):
//!
//! - corridor: the body rectangle's corners against the boundaries
//!   ([`corridor_mpc::CorridorFootprint::Rectangle`]);
//! - keep-out circle of radius `r`: one row per covering circle of the body (radius `rho`,
//!   centred `d` ahead of the reference point on its axis),
//!   `(r + rho)² - |(x, y) + d (cos psi, sin psi) - c|² <= 0`;
//! - stop line and minimum gap: the body's two front corners behind the line (the gap counted
//!   bumper to bumper);
//! - any other half-plane: all four corners inside it;
//! - a custom expression: on the reference point, as given (the planner cannot know what
//!   geometry it describes).
//!
//! Every row is an expression of `(x, y, psi)`, so the transcription differentiates it exactly
//! like any user constraint. The longitudinal stage and the multi-start, which reason about
//! the reference point, see the same world shrunk to it ([`BodyOutline::point_equivalent`]).

use corridor_api::{Circle, Constraint, ConstraintKind, CorridorSample, Expr, HalfPlane};
use corridor_models::Body;
use corridor_mpc::CorridorFootprint;

/// Which part of the vehicle the planner keeps inside the corridor and clear of obstacles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Footprint {
    /// The reference point alone, with the constraints exactly as higher-level software gave
    /// them: the paper's section V, where the scenario inflates obstacles by the vehicle's
    /// size. For reproducing the paper.
    ReferencePoint,
    /// The vehicle's body outline ([`corridor_models::VehicleModel::body`]) when it has one,
    /// else the reference point (the default: what the paper's API promises, that
    /// higher-level software need not know the vehicle's size).
    #[default]
    Body,
}

impl Footprint {
    /// `"reference-point"` or `"body"`.
    pub fn name(self) -> &'static str {
        match self {
            Footprint::ReferencePoint => "reference-point",
            Footprint::Body => "body",
        }
    }

    /// The footprint called `name` ([`Footprint::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "reference-point" => Some(Footprint::ReferencePoint),
            "body" => Some(Footprint::Body),
            _ => None,
        }
    }
}

/// The names [`Footprint::from_name`] accepts.
pub const FOOTPRINT_NAMES: [&str; 2] = ["reference-point", "body"];

/// Most covering circles per body: beyond 8 a keep-out circle costs more rows than it gains.
const MAX_COVERING_CIRCLES: usize = 8;

/// The body's geometry as the planner uses it in every problem.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyOutline {
    body: Body,
    circles: Vec<corridor_models::BodyCircle>,
}

impl BodyOutline {
    /// The outline of `body`, covered by `ceil(length / width)` circles (at most 8): each
    /// piece is no longer than the body is wide, so a circle sticks out sideways by at most
    /// `(sqrt(2) - 1) / 2` of the width (0.38 m for a 1.85 m wide car; 0.27 m for the paper
    /// car's 6.67 × 1.85 m with 4 circles).
    pub fn new(body: Body) -> Self {
        let pieces = (body.length_m() / body.width_m).ceil();
        let count = if pieces.is_finite() && pieces >= 1.0 {
            (pieces as usize).min(MAX_COVERING_CIRCLES)
        } else {
            1
        };
        Self {
            body,
            circles: body.covering_circles(count),
        }
    }

    /// The body.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The covering circles.
    pub fn circles(&self) -> &[corridor_models::BodyCircle] {
        &self.circles
    }

    /// The corridor rows' footprint.
    pub fn corridor_footprint(&self) -> CorridorFootprint {
        CorridorFootprint::Rectangle {
            front_m: self.body.front_m,
            rear_m: self.body.rear_m,
            half_width_m: 0.5 * self.body.width_m,
        }
    }

    /// Appends to `out` the rows that keep the body where `c` keeps the reference point (see
    /// the module docs).
    pub fn applied(&self, c: &Constraint, out: &mut Vec<Constraint>) {
        match *c.kind() {
            ConstraintKind::KeepOutCircle(circle) => {
                out.extend(self.circles.iter().map(|b| keep_out_row(&circle, b)));
            }
            ConstraintKind::StopLine { .. } | ConstraintKind::MinGapBehind { .. } => {
                if let Some(h) = c.kind().half_plane() {
                    out.extend(
                        self.body.corners()[..2]
                            .iter()
                            .map(|&o| half_plane_row(&h, o)),
                    );
                }
            }
            ConstraintKind::HalfPlane(h) => {
                out.extend(self.body.corners().iter().map(|&o| half_plane_row(&h, o)));
            }
            ConstraintKind::Custom => out.push(c.clone()),
        }
    }

    /// `c` as it constrains the reference point once the body is accounted for, for the
    /// planner's reasoning about the reference point: a keep-out circle grown by the covering
    /// circles' radius, a stop line or gap moved back by the front overhang, a half-plane by
    /// the body's largest extent along its normal at the corridor heading `heading` (rad); a
    /// custom constraint unchanged.
    pub fn point_equivalent(&self, c: &Constraint, heading: f64) -> Constraint {
        let grow = self.circles.first().map_or(0.0, |b| b.radius_m);
        match *c.kind() {
            ConstraintKind::KeepOutCircle(k) => {
                Constraint::keep_out_circle(k.center_x, k.center_y, k.radius + grow)
            }
            ConstraintKind::StopLine {
                line_x,
                line_y,
                heading: h,
            } => {
                let (s, co) = h.sin_cos();
                let back = self.body.front_m;
                Constraint::stop_line(line_x - back * co, line_y - back * s, h)
            }
            ConstraintKind::MinGapBehind {
                lead_x,
                lead_y,
                heading: h,
                gap,
            } => Constraint::min_gap_behind(lead_x, lead_y, h, gap + self.body.front_m),
            ConstraintKind::HalfPlane(h) => {
                let (s, co) = heading.sin_cos();
                let extent = self
                    .body
                    .corners()
                    .iter()
                    .map(|o| h.ax * (co * o[0] - s * o[1]) + h.ay * (s * o[0] + co * o[1]))
                    .fold(0.0, f64::max);
                Constraint::half_plane(h.ax, h.ay, h.b - extent)
            }
            ConstraintKind::Custom => c.clone(),
        }
    }

    /// The corridor as the reference point may use it: each side narrowed by half the body's
    /// width (never below 0).
    pub fn narrowed(&self, sample: &CorridorSample) -> CorridorSample {
        let w = 0.5 * self.body.width_m;
        CorridorSample {
            left: (sample.left - w).max(0.0),
            right: (sample.right - w).max(0.0),
            ..*sample
        }
    }
}

/// The point `o = (forward, left)` of the body frame, in the world frame, as expressions.
fn body_point(o: [f64; 2]) -> (Expr, Expr) {
    let (c, s) = (Expr::psi().cos(), Expr::psi().sin());
    let x = Expr::x() + o[0] * c.clone() - o[1] * s.clone();
    let y = Expr::y() + o[0] * s + o[1] * c;
    (x, y)
}

/// The covering circle `b` outside the keep-out circle `k`.
fn keep_out_row(k: &Circle, b: &corridor_models::BodyCircle) -> Constraint {
    let (x, y) = body_point([b.offset_m, 0.0]);
    let r = k.radius + b.radius_m;
    Constraint::custom(r * r - (x - k.center_x).powi(2) - (y - k.center_y).powi(2))
}

/// The body point `o` inside the half-plane `h`.
fn half_plane_row(h: &HalfPlane, o: [f64; 2]) -> Constraint {
    let (x, y) = body_point(o);
    Constraint::custom(h.ax * x + h.ay * y - h.b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::State;

    const CAR: Body = Body {
        width_m: 1.8,
        front_m: 3.5,
        rear_m: 1.0,
    };

    fn corner_world(z: &State, o: [f64; 2]) -> (f64, f64) {
        let (s, c) = z.psi.sin_cos();
        (z.x + c * o[0] - s * o[1], z.y + s * o[0] + c * o[1])
    }

    #[test]
    fn a_keep_out_circle_becomes_one_row_per_covering_circle_at_its_edge() {
        let outline = BodyOutline::new(CAR);
        assert_eq!(outline.circles().len(), 3);
        let mut rows = Vec::new();
        outline.applied(&Constraint::keep_out_circle(10.0, 2.0, 1.0), &mut rows);
        assert_eq!(rows.len(), 3);
        for (row, b) in rows.iter().zip(outline.circles()) {
            // The covering circle's centre exactly on the grown circle: the row is 0.
            let psi = 0.3_f64;
            let reach = 1.0 + b.radius_m;
            let centre = (10.0 - reach, 2.0);
            let z = State::new(
                centre.0 - b.offset_m * psi.cos(),
                centre.1 - b.offset_m * psi.sin(),
                psi,
                5.0,
            );
            assert!(row.evaluate(&z).abs() < 1e-9, "{}", row.evaluate(&z));
        }
    }

    #[test]
    fn a_stop_line_holds_the_front_corners_and_a_half_plane_all_four() {
        let outline = BodyOutline::new(CAR);
        let mut rows = Vec::new();
        outline.applied(&Constraint::stop_line(40.0, 0.0, 0.0), &mut rows);
        assert_eq!(rows.len(), 2);
        let z = State::new(30.0, 0.5, 0.2, 3.0);
        for (row, o) in rows.iter().zip([[3.5, 0.9], [3.5, -0.9]]) {
            let (x, _) = corner_world(&z, o);
            assert!((row.evaluate(&z) - (x - 40.0)).abs() < 1e-12);
        }
        rows.clear();
        outline.applied(&Constraint::half_plane(0.0, 1.0, 4.0), &mut rows);
        assert_eq!(rows.len(), 4);
        rows.clear();
        let custom = Constraint::custom(Expr::v() - 3.0);
        outline.applied(&custom, &mut rows);
        assert_eq!(rows, vec![custom]);
    }

    #[test]
    fn the_point_equivalents_move_the_constraints_by_the_body() {
        let outline = BodyOutline::new(CAR);
        let gap = outline.point_equivalent(&Constraint::min_gap_behind(50.0, 0.0, 0.0, 5.0), 0.0);
        assert_eq!(gap.kind().half_plane().unwrap().b, 50.0 - 8.5);
        let stop = outline.point_equivalent(&Constraint::stop_line(40.0, 0.0, 0.0), 0.0);
        assert!(matches!(stop.kind(), ConstraintKind::StopLine { .. }));
        assert_eq!(stop.kind().half_plane().unwrap().b, 40.0 - 3.5);
        let circle = outline.point_equivalent(&Constraint::keep_out_circle(1.0, 2.0, 1.0), 0.0);
        let grown = circle.kind().circle().unwrap().radius;
        assert!((grown - (1.0 + outline.circles()[0].radius_m)).abs() < 1e-12);
        let sample = CorridorSample::new(0.0, 0.0, 0.0, 2.0, 0.5);
        let n = outline.narrowed(&sample);
        assert_eq!((n.left, n.right), (1.1, 0.0));
    }

    #[test]
    fn footprint_names_round_trip() {
        for name in FOOTPRINT_NAMES {
            assert_eq!(Footprint::from_name(name).unwrap().name(), name);
        }
        assert_eq!(Footprint::from_name("corners"), None);
    }
}
