//! The corridor as the longitudinal stage sees it: centre-line stations with their speed
//! limits and braking envelope, and where each step's constraints block the cross-section.

use super::{
    ProfileInput, ProfileLimits, ProfileStep, Reach, ReferenceSpeedSettings, SpeedProfile,
};
use corridor_api::{Circle, Constraint, CorridorSample, HalfPlane, State};

/// Bisection steps locating where a constraint starts to block the corridor inside a segment.
const BLOCK_BISECTION_STEPS: usize = 12;

/// A point of the centre line with the corridor's cross-section and speed limit there.
#[derive(Clone, Copy, Debug)]
pub(super) struct Station {
    /// Arc length, m.
    s: f64,
    /// Centre point, m.
    c: [f64; 2],
    /// Left normal (unit).
    n: [f64; 2],
    /// Corridor half-widths to the left and right, m.
    left: f64,
    right: f64,
    /// Speed limits at the station.
    limits: Limits,
}

/// Speed limits at one point, m/s.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Limits {
    /// What the driver means to keep: the desired speed, within the hard limit.
    desired: f64,
    /// What the vehicle must keep: its top speed and, in a bend, its lateral limit.
    hard: f64,
}

impl Limits {
    /// The limit `which`, m/s.
    fn get(&self, which: Limit) -> f64 {
        match which {
            Limit::Desired => self.desired,
            Limit::Hard => self.hard,
        }
    }
}

/// Which of the [`Limits`] a check is against.
#[derive(Clone, Copy, Debug)]
pub(super) enum Limit {
    /// The desired speed (and the hard limit), approached at the comfort deceleration.
    Desired,
    /// The vehicle's own limits, approached at its full braking.
    Hard,
}

impl Station {
    fn of(s: f64, c: &CorridorSample, limits: Limits) -> Self {
        let (nx, ny) = c.left_normal();
        Self {
            s,
            c: [c.center_x, c.center_y],
            n: [nx, ny],
            left: c.left,
            right: c.right,
            limits,
        }
    }

    /// The station moved `ds` (m) along its own heading.
    fn advanced(&self, ds: f64) -> Self {
        let heading = [self.n[1], -self.n[0]];
        Self {
            s: self.s + ds,
            c: [self.c[0] + ds * heading[0], self.c[1] + ds * heading[1]],
            ..*self
        }
    }

    fn lerp(&self, other: &Station, t: f64) -> CrossSection {
        let mix = |a: f64, b: f64| a + t * (b - a);
        let l = |st: &Station| [st.c[0] + st.left * st.n[0], st.c[1] + st.left * st.n[1]];
        let r = |st: &Station| [st.c[0] - st.right * st.n[0], st.c[1] - st.right * st.n[1]];
        let (l0, l1, r0, r1) = (l(self), l(other), r(self), r(other));
        let c = [mix(self.c[0], other.c[0]), mix(self.c[1], other.c[1])];
        CrossSection {
            left: [mix(l0[0], l1[0]), mix(l0[1], l1[1])],
            centre: c,
            right: [mix(r0[0], r1[0]), mix(r0[1], r1[1])],
        }
    }
}

/// The corridor's cross-section at one arc length: its left edge, centre and right edge, m.
#[derive(Clone, Copy, Debug)]
struct CrossSection {
    left: [f64; 2],
    centre: [f64; 2],
    right: [f64; 2],
}

/// How one constraint can block the corridor.
enum Blocker<'a> {
    HalfPlane(HalfPlane),
    Circle(Circle),
    /// A circle, "blocking" wherever it reaches into the cross-section at all.
    Touching(Circle),
    /// Known only by its expression: blocked where it is violated at both edges and the centre
    /// (with the corridor heading and the desired speed as `psi` and `v`).
    Expression(&'a Constraint, f64, f64),
}

impl Blocker<'_> {
    fn blocks(&self, x: &CrossSection) -> bool {
        match self {
            Blocker::HalfPlane(h) => {
                h.residual(x.left[0], x.left[1]) > 0.0 && h.residual(x.right[0], x.right[1]) > 0.0
            }
            Blocker::Circle(c) => {
                let inside = |p: [f64; 2]| {
                    (p[0] - c.center_x).powi(2) + (p[1] - c.center_y).powi(2) < c.radius.powi(2)
                };
                inside(x.left) && inside(x.right)
            }
            Blocker::Touching(c) => {
                // Distance from the centre to the segment between the edges.
                let (d, p) = (
                    [x.right[0] - x.left[0], x.right[1] - x.left[1]],
                    [c.center_x - x.left[0], c.center_y - x.left[1]],
                );
                let len2 = d[0] * d[0] + d[1] * d[1];
                let t = if len2 > 0.0 {
                    ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let q = [p[0] - t * d[0], p[1] - t * d[1]];
                q[0] * q[0] + q[1] * q[1] < c.radius * c.radius
            }
            Blocker::Expression(c, psi, v) => [x.left, x.centre, x.right]
                .iter()
                .all(|p| c.evaluate(&State::new(p[0], p[1], *psi, *v)) > 0.0),
        }
    }
}

impl SpeedProfile {
    pub(super) fn fill_stations(
        &mut self,
        steps: &(impl ProfileInput + ?Sized),
        limits: &ProfileLimits,
    ) {
        self.stations.clear();
        let limit = |st: &ProfileStep<'_>| {
            let mut hard = limits.speed_max_mps;
            if let Some(a_lat) = limits.lateral_accel_max_mps2.filter(|a| a.is_finite()) {
                if st.curvature.abs() > 1e-9 {
                    hard = hard.min((a_lat / st.curvature.abs()).sqrt());
                }
            }
            let hard = hard.max(0.0);
            Limits {
                desired: st.desired_speed_mps.clamp(0.0, hard),
                hard,
            }
        };
        let first = &steps.step(0);
        // The vehicle's own station: step 1's sample moved back to s = 0.
        let at_car = Station::of(first.s_m, first.corridor, limit(first)).advanced(-first.s_m);
        self.stations.push(Station { s: 0.0, ..at_car });
        for i in 0..steps.len() {
            let st = steps.step(i);
            let s = st.s_m.max(self.stations.last().map_or(0.0, |p| p.s));
            self.stations.push(Station::of(s, st.corridor, limit(&st)));
        }
    }

    /// `envelope[i]`: the highest speeds at station `i` from which every later limit can be met
    /// braking at `comfort_decel` (the desired speed and the hard limits) and at `full_decel`
    /// (the hard limits alone).
    pub(super) fn fill_envelope(&mut self, comfort_decel: f64, full_decel: f64) {
        self.envelope.clear();
        self.envelope.resize(self.stations.len(), Limits::default());
        let mut next: Option<(f64, Limits)> = None;
        for i in (0..self.stations.len()).rev() {
            let st = &self.stations[i];
            let mut v = st.limits;
            if let Some((s1, v1)) = next {
                let ds = (s1 - st.s).max(0.0);
                v.desired = v
                    .desired
                    .min((v1.desired * v1.desired + 2.0 * comfort_decel * ds).sqrt());
                v.hard = v
                    .hard
                    .min((v1.hard * v1.hard + 2.0 * full_decel * ds).sqrt());
            }
            self.envelope[i] = v;
            next = Some((st.s, v));
        }
    }

    /// The speed limit `which` (with its braking envelope) at arc length `s`, m/s.
    pub(super) fn limit_at(&self, s: f64, which: Limit) -> f64 {
        let pick = |l: &Limits| l.get(which);
        let decel = match which {
            Limit::Desired => self.comfort_decel,
            Limit::Hard => self.full_decel,
        };
        let i = self.stations.partition_point(|st| st.s <= s);
        if i == 0 || i >= self.stations.len() {
            let at = if i == 0 { 0 } else { self.envelope.len() - 1 };
            return self.envelope.get(at).map_or(0.0, pick);
        }
        let (a, b) = (&self.stations[i - 1], &self.stations[i]);
        let t = if b.s > a.s {
            (s - a.s) / (b.s - a.s)
        } else {
            1.0
        };
        let here = pick(&a.limits) + t * (pick(&b.limits) - pick(&a.limits));
        let ahead = (pick(&self.envelope[i]).powi(2) + 2.0 * decel * (b.s - s).max(0.0)).sqrt();
        here.min(ahead)
    }

    /// `caps[k - 1]`: where step `k`'s constraints first block the corridor, less the margin.
    /// Scanned as far as the profile could be at the horizon's end plus its stopping distance
    /// from there (a cap beyond that is never reached, beyond the horizon included).
    pub(super) fn fill_caps(
        &mut self,
        steps: &(impl ProfileInput + ?Sized),
        reach: &Reach,
        settings: &ReferenceSpeedSettings,
    ) {
        self.caps.clear();
        let t_n = *self.times.last().expect("at least one step");
        let v_n = reach.speed_at(t_n);
        let until =
            reach.at(t_n) + v_n * v_n / (2.0 * settings.comfort_decel_mps2) + settings.cap_margin_m;
        self.extend_stations(until);
        for i in 0..steps.len() {
            let st = steps.step(i);
            let mut cap = f64::INFINITY;
            for c in st.constraints {
                let blocker = match (c.kind().half_plane(), c.kind().circle()) {
                    (Some(h), _) => Blocker::HalfPlane(h),
                    (None, Some(circle)) => Blocker::Circle(circle),
                    (None, None) => {
                        Blocker::Expression(c, st.corridor.heading, st.desired_speed_mps.max(0.0))
                    }
                };
                if let Some(s) = self.first_blocked(&blocker, until.min(cap)) {
                    // A circle that blocks the road further on is stopped for where it first
                    // reaches into the corridor: squeezing along its flank leads nowhere.
                    let s = match blocker {
                        Blocker::Circle(c) => {
                            self.first_blocked(&Blocker::Touching(c), s).unwrap_or(s)
                        }
                        _ => s,
                    };
                    cap = cap.min(s);
                }
            }
            self.caps.push(cap - settings.cap_margin_m);
        }
    }

    /// Makes the stations reach `until` (m), continuing the last one straight.
    fn extend_stations(&mut self, until: f64) {
        let last = *self.stations.last().expect("stations");
        if last.s < until {
            self.stations.push(last.advanced(until - last.s + 1.0));
            let last = self.envelope.last().copied().unwrap_or_default();
            self.envelope.push(last);
        }
    }

    /// The first arc length up to `until` (m) at which `blocker` blocks the cross-section.
    fn first_blocked(&self, blocker: &Blocker<'_>, until: f64) -> Option<f64> {
        let first = self.stations.first()?;
        if blocker.blocks(&first.lerp(first, 0.0)) {
            return Some(0.0);
        }
        for pair in self.stations.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if a.s > until {
                return None;
            }
            if !blocker.blocks(&a.lerp(b, 1.0)) {
                continue;
            }
            // Blocked at `b`, free at `a`: bisect for the boundary.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..BLOCK_BISECTION_STEPS {
                let mid = 0.5 * (lo + hi);
                if blocker.blocks(&a.lerp(b, mid)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(a.s + lo * (b.s - a.s));
        }
        None
    }
}
