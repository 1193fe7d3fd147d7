//! The multi-start around keep-out circles: the circles worth it, the sides each can be
//! passed on, and the guesses pushed to one side of them.

use super::solve::{Round, StepClock};
use super::TrajectoryPlanner;
use crate::plan::StartKind;
use corridor_api::{Constraint, CorridorSample, State};
use corridor_models::{VehicleModel, NU};

/// A keep-out circle of the user constraints, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Circle {
    /// Centre, m.
    pub(super) x: f64,
    /// Centre, m.
    pub(super) y: f64,
    /// Radius, m.
    pub(super) radius: f64,
}

/// A side of the corridor, seen along its heading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Side {
    /// Left of the heading (counter-clockwise).
    Left,
    /// Right of the heading.
    Right,
}

impl Side {
    /// Both sides, in the order the multi-start tries them.
    const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// `+1` left, `-1` right: the sign of a lateral offset on this side.
    fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// The start a guess pushed to this side is reported as.
    fn start(self) -> StartKind {
        match self {
            Side::Left => StartKind::Left,
            Side::Right => StartKind::Right,
        }
    }
}

/// A circle worth a multi-start, with the sides on which the vehicle's reference point has
/// room to pass between it and the corridor's boundary.
#[derive(Clone, Copy, Debug)]
struct PassableCircle {
    circle: Circle,
    left: bool,
    right: bool,
}

impl PassableCircle {
    fn passable_on(&self, side: Side) -> bool {
        match side {
            Side::Left => self.left,
            Side::Right => self.right,
        }
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Solves from `primary` pushed to each side of the relevant keep-out circles, for each
    /// side every circle can be passed on (and only when the push moved a point); `margin`:
    /// [`CarefulOptions::multi_start_margin_m`](crate::CarefulOptions::multi_start_margin_m), m.
    pub(super) fn solve_pushed_starts(
        &mut self,
        round: &mut Round,
        state: &State,
        primary: &[f64],
        margin: f64,
        clock: &StepClock,
    ) {
        let circles = self.relevant_circles(state, margin);
        if circles.is_empty() {
            return;
        }
        for side in Side::BOTH {
            let open: Vec<Circle> = circles
                .iter()
                .filter(|c| c.passable_on(side))
                .map(|c| c.circle)
                .collect();
            if open.len() < circles.len() {
                continue; // some obstacle cannot be passed on this side
            }
            let mut pushed = std::mem::take(&mut self.scratch.pushed);
            pushed.clear();
            pushed.extend_from_slice(primary);
            if self.push_guess(&mut pushed, &open, side, margin) {
                self.attempt(round, &pushed, None, side.start(), clock);
            }
            self.scratch.pushed = pushed;
        }
    }

    /// The keep-out circles worth a multi-start: ahead of the vehicle (not yet passed) and
    /// within reach of the horizon, each with the sides that leave the vehicle's reference
    /// point room to pass between circle and boundary.
    fn relevant_circles(&self, state: &State, margin: f64) -> Vec<PassableCircle> {
        let steps = &self.data.steps;
        let reach = steps.last().map_or(0.0, |c| {
            ((c.corridor.center_x - state.x).powi(2) + (c.corridor.center_y - state.y).powi(2))
                .sqrt()
        });
        let (sh, ch) = state.psi.sin_cos();
        let mut out = Vec::new();
        let lists = (0..steps.len()).map(|i| self.reference_step(i).1);
        for circle in keep_out_circles(lists) {
            let Circle {
                x: ox,
                y: oy,
                radius: r,
            } = circle;
            let ahead = (ox - state.x) * ch + (oy - state.y) * sh;
            if ahead < -r || ahead > reach + r + margin {
                continue;
            }
            // The corridor sample nearest to the circle decides the room on each side.
            let corridors = (0..steps.len()).map(|i| self.reference_step(i).0);
            let nearest = corridors.min_by(|a, b| {
                let da = (a.center_x - ox).powi(2) + (a.center_y - oy).powi(2);
                let db = (b.center_x - ox).powi(2) + (b.center_y - oy).powi(2);
                da.total_cmp(&db)
            });
            let Some(c) = nearest else { continue };
            let lateral = c.lateral_offset(ox, oy);
            out.push(PassableCircle {
                circle,
                left: c.left - (lateral + r) > 0.0,
                right: c.right - (r - lateral) > 0.0,
            });
        }
        out
    }

    /// Pushes every guessed position whose footprint lies within a keep-out circle (plus the
    /// margin) to the circle's `side` of the corridor heading: the reference point, or with a
    /// body outline each covering circle's centre on the body's axis (the circles are the
    /// reference-point equivalents, grown by the covering radius). Returns whether any point
    /// moved.
    fn push_guess(&self, w: &mut [f64], circles: &[Circle], side: Side, margin: f64) -> bool {
        let stride = M::NX + NU;
        let mut moved = false;
        let offsets = self.outline.as_ref().map(|o| o.circles());
        for k in 1..=self.settings.horizon.steps() {
            let start = k * stride;
            let z = M::vector(|i| w[start + i]);
            let api = self.model.api_state(&z);
            let c: &CorridorSample = &self.data.steps[k - 1].corridor;
            let (nx, ny) = c.left_normal();
            let (mut x, mut y) = (api.x, api.y);
            let (sh, ch) = api.psi.sin_cos();
            for o in circles {
                // The body points' offsets along the heading (the reference point alone
                // without an outline); the largest push any of them needs moves them all.
                let mut shift: Option<f64> = None;
                let along = offsets.into_iter().flatten().map(|b| b.offset_m);
                for d in along.chain(offsets.is_none().then_some(0.0)) {
                    let (dx, dy) = (x + d * ch - o.x, y + d * sh - o.y);
                    if dx * dx + dy * dy < (o.radius + margin).powi(2) {
                        let lateral = nx * dx + ny * dy;
                        let need = side.sign() * (o.radius + margin) - lateral;
                        shift =
                            Some(shift.map_or(
                                need,
                                |s| {
                                    if need.abs() > s.abs() {
                                        need
                                    } else {
                                        s
                                    }
                                },
                            ));
                    }
                }
                if let Some(shift) = shift {
                    x += shift * nx;
                    y += shift * ny;
                    moved = true;
                }
            }
            // Only the components that depend on the position change; a model's other
            // states (beyond the API's four) keep their guessed values.
            let base = self.model.model_state(&api);
            let pushed = self.model.model_state(&State::new(x, y, api.psi, api.v));
            for i in 0..M::NX {
                if pushed.as_ref()[i] != base.as_ref()[i] {
                    w[start + i] = pushed.as_ref()[i];
                }
            }
        }
        moved
    }
}

/// The distinct keep-out circles among the steps' constraints, from their kinds' geometry.
fn keep_out_circles<'a>(steps: impl Iterator<Item = &'a [Constraint]>) -> Vec<Circle> {
    let mut out: Vec<Circle> = Vec::new();
    for s in steps {
        for c in s.iter().filter_map(|c| c.kind().circle()) {
            let circle = Circle {
                x: c.center_x,
                y: c.center_y,
                radius: c.radius,
            };
            let seen = out.iter().any(|o| {
                (o.x - circle.x).abs() < 1e-9
                    && (o.y - circle.y).abs() < 1e-9
                    && (o.radius - circle.radius).abs() < 1e-9
            });
            if !seen {
                out.push(circle);
            }
        }
    }
    out
}
