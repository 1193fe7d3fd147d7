//! The five cost terms of the paper's eq. 7 (and the speed-term variants), generic over the
//! scalar so that one definition gives values and exact derivatives.

use super::{MpcTranscription, StepNumbers};
use crate::data::{CostWeights, SpeedTerm};
use crate::EvalError;
use corridor_api::HalfPlane;
use corridor_models::{Scalar, VehicleModel, NU};

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// The unweighted value of each of the five cost terms at a point (see [`CostWeights`] for
/// their definitions and units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CostTerms {
    /// `J_accuracy`, m².
    pub accuracy: f64,
    /// `J_speed`, (m/s)².
    pub speed: f64,
    /// `J_jerk`, (m/s²)².
    pub jerk: f64,
    /// `J_steering`, deg².
    pub steering: f64,
    /// `J_accel`, (m/s²)².
    pub accel: f64,
}

impl CostTerms {
    /// `J` for the given weights.
    pub fn weighted(&self, w: &CostWeights) -> f64 {
        w.accuracy * self.accuracy
            + w.speed * self.speed
            + w.jerk * self.jerk
            + w.steering * self.steering
            + w.accel * self.accel
    }
}

/// The smoothing speed `eps` of [`SpeedTerm::Directional`], m/s: at `v = v_des` a heading
/// error `theta` costs about `eps v theta²` (instead of `v² theta²` for
/// [`SpeedTerm::VelocityVector`]).
pub const DIRECTIONAL_EPSILON_MPS: f64 = 0.1;

/// The state cost terms `(J_accuracy, J_speed)` of one step, unweighted (see
/// [`speed_cost`] for `vel`).
#[inline(always)]
pub(super) fn state_cost<S: Scalar>(
    p: &[S; 4],
    vel: Option<[S; 2]>,
    st: &StepNumbers,
    speed: SpeedTerm,
) -> (S, S) {
    (accuracy_cost(p, st), speed_cost(p, vel, st, speed))
}

/// `J_accuracy` of one step, unweighted, m²: the squared distance of the API position
/// `(p[0], p[1])` from the centre-line sample.
#[inline(always)]
pub(super) fn accuracy_cost<S: Scalar>(p: &[S; 4], st: &StepNumbers) -> S {
    let dx = p[0] - st.center[0];
    let dy = p[1] - st.center[1];
    dx * dx + dy * dy
}

/// `J_speed` of one step, unweighted, (m/s)².
///
/// `vel` is the velocity `(xdot, ydot)` of the reference point from the model's dynamics at
/// `(z_k, u_k)` (m/s) where the stage has a control (`k < N`); without it (`k = N`) the
/// velocity is taken along the yaw, `v (cos psi, sin psi)`.
#[inline(always)]
pub(super) fn speed_cost<S: Scalar>(
    p: &[S; 4],
    vel: Option<[S; 2]>,
    st: &StepNumbers,
    speed: SpeedTerm,
) -> S {
    speed_cost_at(lateral_offset(p, st), p, vel, st, speed)
}

/// The signed lateral offset `n` (m, positive to the left) of the API position `(p[0], p[1])`
/// from the centre-line sample, along the corridor's left normal.
#[inline(always)]
pub(super) fn lateral_offset<S: Scalar>(p: &[S; 4], st: &StepNumbers) -> S {
    (p[0] - st.center[0]) * st.normal[0] + (p[1] - st.center[1]) * st.normal[1]
}

/// [`speed_cost`] with the lateral offset `n` ([`lateral_offset`]) given: the position
/// `(p[0], p[1])` enters the speed term only through `n` (and is not read here), so the
/// Hessian can take `n` as one input instead of `x` and `y` (see
/// [`OffsetReduction`]).
#[inline(always)]
pub(super) fn speed_cost_at<S: Scalar>(
    n: S,
    p: &[S; 4],
    vel: Option<[S; 2]>,
    st: &StepNumbers,
    speed: SpeedTerm,
) -> S {
    match speed {
        SpeedTerm::Paper => {
            let dv = p[3] - st.v_des;
            dv * dv
        }
        SpeedTerm::VelocityVector => {
            let [vx, vy] = vel.unwrap_or_else(|| {
                let (s, c) = p[2].sin_cos();
                [p[3] * c, p[3] * s]
            });
            let ex = vx - st.v_des * st.heading_cs[0];
            let ey = vy - st.v_des * st.heading_cs[1];
            ex * ex + ey * ey
        }
        SpeedTerm::Directional => {
            // e = v - v_des; D = v (1 - cos(psi - psi_d)) >= 0 is the progress lost to the
            // heading error. J = e² + D² + 2 sqrt(e² + eps²) D >= max(e², (e - D)²): neither
            // keeping |v| while progressing less nor turning instead of braking can beat
            // driving straight; smooth everywhere.
            //
            // Speeds are measured as rates of progress along the centre line: at a lateral
            // offset `n` from a centre line of curvature `kappa` a speed `v` along the road
            // moves the centre-line point at `v / (1 - kappa n)`; `g = exp(kappa n)` is that
            // factor to first order, smooth and never singular, and `(1 - kappa n) g <= 1`
            // makes any offset (inside or outside of a bend) at a given centre-line progress
            // cost a little more speed term than the centre, never less. Without it a car
            // behind a slower one on a bend keeps more speed on the outside edge (same
            // centre-line progress, smaller deficit) and runs there.
            let g = (n * st.curvature).exp();
            let e = p[3] * g - st.v_des;
            let [vx, vy] = vel.unwrap_or_else(|| {
                let (s, c) = p[2].sin_cos();
                [p[3] * c, p[3] * s]
            });
            let loss = (p[3] - (vx * st.heading_cs[0] + vy * st.heading_cs[1])) * g;
            let eps2 = DIRECTIONAL_EPSILON_MPS * DIRECTIONAL_EPSILON_MPS;
            // The progress deficit `q = max(0, v_des - progress)` (smoothed; progress =
            // `e + v_des - D`): behind a slower car the first three terms are flat along
            // "same progress, more speed spent sideways" (`e² + D² + 2|e|D = P²` for
            // `e = D - P`), so weaving at the desired speed costs no more than braking to the
            // lead's; `2 w q D` makes it cost `2 w P D` more. Near `v = v_des` on a free road
            // `q ~ D`, so a lane change's heading error pays only `~ 2 w D²`.
            let deficit = loss - e;
            let q = (deficit + (deficit * deficit + eps2).sqrt()) * 0.5;
            e * e
                + loss * loss
                + ((e * e + eps2).sqrt() + st.margin + q * st.deficit_weight) * loss * 2.0
        }
    }
}

/// The control cost terms `(J_jerk, J_steering, J_accel)` of the element
/// `(u_{k-1}, u_k)`, unweighted; `prev` is `None` for `k = 0` without a previous control.
#[inline(always)]
pub(super) fn control_cost<S: Scalar>(prev: Option<[S; NU]>, cur: [S; NU]) -> (S, S, S) {
    let accel = cur[0] * cur[0];
    match prev {
        Some(p) => {
            let da = cur[0] - p[0];
            let dd = (cur[1] - p[1]) * DEG_PER_RAD;
            (da * da, dd * dd, accel)
        }
        None => (S::constant(0.0), S::constant(0.0), accel),
    }
}

/// A corridor row `a_x x + a_y y - b` (`<= 0` inside) at the API position `(p[0], p[1])`, m.
#[inline]
pub(super) fn corridor_row<S: Scalar>(p: &[S; 4], h: &HalfPlane) -> S {
    p[0] * h.ax + p[1] * h.ay - h.b
}

/// A corridor row at the body point `o = (forward, left)` (m, body frame) of the API state
/// `p`: [`corridor_row`] at `(x, y) + R(psi) o`, m. The reference point itself (`o = 0`)
/// takes the linear path, so its rows and their derivatives are those of [`corridor_row`].
#[inline]
pub(super) fn body_corridor_row<S: Scalar>(p: &[S; 4], h: &HalfPlane, o: [f64; 2]) -> S {
    if o == [0.0, 0.0] {
        return corridor_row(p, h);
    }
    let (s, c) = p[2].sin_cos();
    let px = p[0] + c * o[0] - s * o[1];
    let py = p[1] + s * o[0] + c * o[1];
    px * h.ax + py * h.ay - h.b
}

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// The value of each of the five cost terms at `w`, without the cost weights but with the
    /// time grid's (1 on a uniform grid; see [`StageWeights`](crate::StageWeights)), so that
    /// [`CostTerms::weighted`] is the objective (the soft-corridor penalty, when present, is
    /// not one of them; see [`MpcTranscription::corridor_excess`]).
    ///
    /// # Errors
    /// [`EvalError`] if `w` has the wrong length.
    pub fn cost_terms(&self, w: &[f64]) -> Result<CostTerms, EvalError> {
        self.check_len("cost terms", w)?;
        let mut t = CostTerms::default();
        for (i, st) in self.steps.iter().enumerate() {
            let p = self.api_f64(w, i + 1);
            let vel = self.velocity_f64(w, i + 1);
            let (acc, spd) = state_cost(&p, vel, st, self.speed_term);
            t.accuracy += acc * st.time_weight;
            t.speed += spd * st.time_weight;
        }
        for k in 0..self.layout.horizon() {
            let (jerk, steer, accel) = control_cost(self.prev_control(w, k), self.control(w, k));
            let sw = self.stage_weights[k];
            t.jerk += jerk * sw.change;
            t.steering += steer * sw.change;
            t.accel += accel * sw.running;
        }
        Ok(t)
    }

    pub(super) fn state_objective<S: Scalar>(
        &self,
        p: &[S; 4],
        vel: Option<[S; 2]>,
        st: &StepNumbers,
    ) -> S {
        let (acc, spd) = state_cost(p, vel, st, self.speed_term);
        (acc * self.weights.accuracy + spd * self.weights.speed) * st.time_weight
    }

    /// The weighted control terms of stage `k` (with the grid's time weights).
    #[inline(always)]
    pub(super) fn control_objective<S: Scalar>(
        &self,
        k: usize,
        prev: Option<[S; NU]>,
        cur: [S; NU],
    ) -> S {
        let (jerk, steer, accel) = control_cost(prev, cur);
        let sw = self.stage_weights[k];
        jerk * (self.weights.jerk * sw.change)
            + steer * (self.weights.steering * sw.change)
            + accel * (self.weights.accel * sw.running)
    }
}

#[cfg(test)]
mod tests {
    //! The directional speed term's properties on the cost itself.

    use super::*;
    use corridor_api::HalfPlane;

    /// The directional speed term at the last step (velocity along the yaw) of a straight
    /// corridor along +x with desired speed 8 m/s, for a car at the centre with heading error
    /// `theta` (rad) and speed `v` (m/s).
    fn directional(v: f64, theta: f64, deficit_weight: f64) -> f64 {
        let st = StepNumbers {
            center: [0.0; 2],
            heading_cs: [1.0, 0.0],
            normal: [0.0, 1.0],
            curvature: 0.0,
            margin: 0.0,
            deficit_weight,
            time_weight: 1.0,
            row_planes: [HalfPlane {
                ax: 0.0,
                ay: 1.0,
                b: 2.5,
            }; 4],
            v_des: 8.0,
        };
        state_cost(&[0.0, 0.0, theta, v], None, &st, SpeedTerm::Directional).1
    }

    #[test]
    fn spending_speed_sideways_at_a_progress_deficit_costs_in_proportion_to_it() {
        // Behind a slower car progress is pinned at 5 m/s (deficit P = 3 m/s): keeping more
        // speed by pointing off the road (v cos theta = 5) must cost more than driving straight
        // at 5 m/s, by at least 2 w P D (D = v - 5 the speed that makes no progress).
        let w = 0.5;
        let straight = directional(5.0, 0.0, w);
        for v in [5.25_f64, 5.5, 6.0, 7.0, 8.0, 9.0] {
            let theta = (5.0_f64 / v).acos();
            let extra = directional(v, theta, w) - straight;
            let d = v - 5.0;
            assert!(extra >= 2.0 * w * 3.0 * d * 0.99, "v = {v}: extra {extra}");
            // Without the weight the term is flat along this valley up to the desired speed
            // (to 2 eps D): weaving at the desired speed would cost no more than braking to
            // the lead's.
            if v <= 8.0 {
                let flat = directional(v, theta, 0.0) - directional(5.0, 0.0, 0.0);
                assert!(
                    flat.abs() <= 2.0 * DIRECTIONAL_EPSILON_MPS * d + 1e-9,
                    "v = {v}: {flat}"
                );
            }
        }
    }

    #[test]
    fn no_heading_error_lowers_the_directional_term() {
        // At a deficit, at the desired speed and above it: turning away from the road's
        // direction at a given speed never lowers the term.
        for w in [0.0, 0.5, 2.0] {
            for v in [3.0, 7.9, 8.0, 8.1, 12.0] {
                let straight = directional(v, 0.0, w);
                for theta in [0.01, 0.1, 0.3, 0.7, 1.2, -0.4] {
                    let turned = directional(v, theta, w);
                    assert!(
                        turned >= straight,
                        "w {w} v {v} theta {theta}: {turned} < {straight}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_deficit_weight_leaves_a_lane_change_cheap() {
        // At the desired speed there is no progress deficit but the smoothed one (`q ~ eps/2
        // + D/2`): a 0.1 rad heading error (D = 0.04 m/s) costs about 30 % more with w = 0.5,
        // where the margin m = 0.5 m/s (which narrowed the double lane change's trade-off)
        // costs 5 times as much.
        let base = directional(8.0, 0.1, 0.0);
        let with = directional(8.0, 0.1, 0.5);
        assert!(with > base && with <= base * 1.4, "{base} -> {with}");
        let d = 8.0 * (1.0 - 0.1_f64.cos());
        let with_margin = base + 2.0 * 0.5 * d;
        assert!(with_margin >= 4.0 * base, "{base} -> margin {with_margin}");
    }
}
