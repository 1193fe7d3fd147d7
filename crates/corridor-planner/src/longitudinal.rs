//! The longitudinal stage of the default formulation: how fast the vehicle *can* go along the
//! corridor, before the NLP decides how to steer at that speed.
//!
//! Higher-level software asks for a desired speed without knowing the vehicle or which
//! constraints bind (the paper's API). Tracking that raw desired speed behind a slower lead, at
//! a stop line or into a bend too tight for the vehicle turns the unreachable part (weighted
//! 1e3) into an incentive to spend speed sideways: the NLP weaves. Production planners separate
//! the two questions (path–velocity decomposition); so does this stage. From the corridor
//! samples, the step's constraints and the vehicle's limits it computes the *fastest speed
//! profile the vehicle can actually drive along the centre line*:
//!
//! - **speed limits along the road**: the desired speed, and where the vehicle has a
//!   lateral-acceleration limit, `sqrt(a_lat,max / |kappa|)` in bends; each limit is
//!   approached braking at [`ReferenceSpeedSettings::comfort_decel_mps2`], so the profile
//!   slows *before* a bend, not in it;
//! - **progress caps in time**: at every horizon step `k`, the first arc length at which the
//!   step's constraints block the whole cross-section of the corridor (a stop line, the gap
//!   behind a lead, a keep-out circle wider than the road), less
//!   [`ReferenceSpeedSettings::cap_margin_m`]; the profile stays behind every cap, and from
//!   every state it reaches it can still brake (comfortably if it can, with the vehicle's
//!   full braking otherwise) to stay behind every later cap, including the last cap
//!   extrapolated beyond the horizon at its own speed (a lead keeps driving).
//!
//! The result replaces the desired speed in the NLP's speed term. Since the profile is
//! reachable driving straight along the centre line, and the caps keep it short of the
//! constraints by a margin, the NLP's hard constraints stay inactive while it tracks the
//! profile: no multiplier of a binding gap couples speed to lateral motion, and no speed
//! deficit remains that lateral motion could buy back.
//!
//! Everything here is along the centre line (`s`, m, from the vehicle's projection) and in
//! horizon steps (`k = 1..=N`, step `k` at time `t_k`). Allocation-free after the first call
//! ([`SpeedProfile`] keeps its buffers).

use corridor_api::{Circle, Constraint, CorridorSample, HalfPlane, State};

/// Settings of the longitudinal stage ([`crate::Formulation::Default`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSpeedSettings {
    /// Deceleration the profile plans with for slowing down (to a speed limit ahead, behind a
    /// cap), m/s² (> 0, default 2.0): a careful driver's braking. Where that is not enough the
    /// profile brakes with the vehicle's full braking.
    pub comfort_decel_mps2: f64,
    /// Distance the profile keeps short of every progress cap, m (≥ 0, default 0.5): the NLP's
    /// hard constraint is then not active while it tracks the profile.
    pub cap_margin_m: f64,
    /// Deceleration assumed of a moving cap (a lead vehicle), m/s² (> 0); `None` (the
    /// default): the vehicle's own full braking. At every step the profile stays where full
    /// braking keeps it behind a lead that starts braking this hard then, whatever the
    /// constraints predict (a lead predicted at constant speed may brake) and beyond the
    /// horizon, about which they say nothing. With the vehicle's own braking this is the
    /// safe-distance rule without reaction time: at equal speeds it asks for no more than the
    /// constraints' gap.
    pub lead_decel_mps2: Option<f64>,
}

impl Default for ReferenceSpeedSettings {
    fn default() -> Self {
        Self {
            comfort_decel_mps2: 2.0,
            cap_margin_m: 0.5,
            lead_decel_mps2: None,
        }
    }
}

/// The vehicle's longitudinal and lateral limits the profile respects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileLimits {
    /// Highest speed, m/s.
    pub speed_max_mps: f64,
    /// Highest acceleration, m/s² (> 0).
    pub accel_max_mps2: f64,
    /// Strongest braking, m/s² (< 0).
    pub accel_min_mps2: f64,
    /// Largest lateral acceleration, m/s², if the vehicle has a limit.
    pub lateral_accel_max_mps2: Option<f64>,
}

/// One horizon step as the longitudinal stage sees it.
#[derive(Clone, Copy, Debug)]
pub struct ProfileStep<'a> {
    /// Arc length of the corridor sample along the centre line, m.
    pub s_m: f64,
    /// The corridor sample there.
    pub corridor: &'a CorridorSample,
    /// Curvature of the centre line there, 1/m.
    pub curvature: f64,
    /// The desired speed of the step, m/s.
    pub desired_speed_mps: f64,
    /// The step's constraints.
    pub constraints: &'a [Constraint],
    /// Duration of the step (from step `k - 1` to `k`), s.
    pub dt_s: f64,
}

/// The horizon as the longitudinal stage reads it: step `i` (0-based, horizon step `i + 1`).
pub trait ProfileInput {
    /// Number of horizon steps `N`.
    fn len(&self) -> usize;
    /// Whether there are no steps.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Step `i + 1`.
    fn step(&self, i: usize) -> ProfileStep<'_>;
}

impl ProfileInput for [ProfileStep<'_>] {
    fn len(&self) -> usize {
        <[ProfileStep<'_>]>::len(self)
    }
    fn step(&self, i: usize) -> ProfileStep<'_> {
        self[i]
    }
}

/// Samples of the braking check against a braking lead.
const BRAKING_SAMPLES: usize = 16;
/// Bisection steps for the largest safe acceleration (resolution `range / 2^16`).
const BISECTION_STEPS: usize = 16;
/// Bisection steps locating where a constraint starts to block the corridor inside a segment.
const BLOCK_BISECTION_STEPS: usize = 12;

/// The profile's workspace and result.
#[derive(Clone, Debug, Default)]
pub struct SpeedProfile {
    /// Centre-line stations: station 0 is the vehicle's projection, station `k` step `k`'s
    /// sample, then one straight extension.
    stations: Vec<Station>,
    /// Braking envelope of the speed limits at each station, m/s.
    envelope: Vec<f64>,
    /// Progress cap of each step (index `k - 1`), m; infinite where nothing blocks.
    caps: Vec<f64>,
    /// Start time of each step (index `k - 1` holds `t_k`), s.
    times: Vec<f64>,
    /// The reference speed of each step (index `k - 1`), m/s.
    speeds: Vec<f64>,
    /// The reference's arc length at each step (index `k - 1`), m.
    positions: Vec<f64>,
    /// The longest step, s.
    dt_max: f64,
    /// Deceleration assumed of a moving cap (a lead), m/s² (> 0).
    lead_decel: f64,
    /// The vehicle's full braking, m/s² (> 0).
    full_decel: f64,
}

#[derive(Clone, Copy, Debug)]
struct Station {
    s: f64,
    /// Centre point, m.
    c: [f64; 2],
    /// Left normal (unit).
    n: [f64; 2],
    left: f64,
    right: f64,
    /// Speed limit at the station (desired, curvature, vehicle), m/s.
    limit: f64,
}

impl Station {
    fn of(s: f64, c: &CorridorSample, limit: f64) -> Self {
        let (nx, ny) = c.left_normal();
        Self {
            s,
            c: [c.center_x, c.center_y],
            n: [nx, ny],
            left: c.left,
            right: c.right,
            limit,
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
    /// The reference speed of step `k` (index `k - 1`), m/s, after [`SpeedProfile::compute`].
    pub fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    /// The reference's arc length along the centre line at each step (index `k - 1`), m.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The progress cap of each step (index `k - 1`), m, margin included; infinite where
    /// nothing blocks the corridor within reach.
    pub fn caps(&self) -> &[f64] {
        &self.caps
    }

    /// Computes the fastest profile from the current speed `v0` (m/s) over `steps`.
    pub fn compute(
        &mut self,
        v0: f64,
        steps: &(impl ProfileInput + ?Sized),
        limits: &ProfileLimits,
        settings: &ReferenceSpeedSettings,
    ) {
        self.speeds.clear();
        self.positions.clear();
        if steps.is_empty() {
            return;
        }
        self.fill_stations(steps, limits);
        self.fill_envelope(settings.comfort_decel_mps2);
        self.full_decel = (-limits.accel_min_mps2).max(settings.comfort_decel_mps2);
        self.lead_decel = settings
            .lead_decel_mps2
            .unwrap_or(-limits.accel_min_mps2)
            .max(1e-3);
        self.fill_times(steps);
        let reach = Reach {
            v0: v0.max(0.0),
            accel_max: limits.accel_max_mps2.max(0.0),
            speed_max: limits.speed_max_mps,
        };
        self.fill_caps(steps, &reach, settings);
        self.forward(v0.max(0.0), steps, limits, settings);
    }

    fn fill_stations(&mut self, steps: &(impl ProfileInput + ?Sized), limits: &ProfileLimits) {
        self.stations.clear();
        let limit = |st: &ProfileStep<'_>| {
            let mut v = st.desired_speed_mps.min(limits.speed_max_mps);
            if let Some(a_lat) = limits.lateral_accel_max_mps2.filter(|a| a.is_finite()) {
                if st.curvature.abs() > 1e-9 {
                    v = v.min((a_lat / st.curvature.abs()).sqrt());
                }
            }
            v.max(0.0)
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

    /// `envelope[i]`: the highest speed at station `i` from which every later limit can be met
    /// braking at `decel`.
    fn fill_envelope(&mut self, decel: f64) {
        self.envelope.clear();
        self.envelope.resize(self.stations.len(), 0.0);
        let mut next: Option<(f64, f64)> = None;
        for i in (0..self.stations.len()).rev() {
            let st = &self.stations[i];
            let mut v = st.limit;
            if let Some((s1, v1)) = next {
                v = v.min((v1 * v1 + 2.0 * decel * (s1 - st.s).max(0.0)).sqrt());
            }
            self.envelope[i] = v;
            next = Some((st.s, v));
        }
    }

    /// The speed limit (with its braking envelope) at arc length `s`.
    fn limit_at(&self, s: f64, decel: f64) -> f64 {
        let i = self.stations.partition_point(|st| st.s <= s);
        if i == 0 {
            return self.envelope[0];
        }
        if i >= self.stations.len() {
            return *self.envelope.last().expect("stations");
        }
        let (a, b) = (&self.stations[i - 1], &self.stations[i]);
        let t = if b.s > a.s {
            (s - a.s) / (b.s - a.s)
        } else {
            1.0
        };
        let here = a.limit + t * (b.limit - a.limit);
        let ahead = (self.envelope[i].powi(2) + 2.0 * decel * (b.s - s).max(0.0)).sqrt();
        here.min(ahead)
    }

    fn fill_times(&mut self, steps: &(impl ProfileInput + ?Sized)) {
        self.times.clear();
        let mut t = 0.0;
        self.dt_max = 0.0;
        for i in 0..steps.len() {
            let st = steps.step(i);
            t += st.dt_s;
            self.dt_max = self.dt_max.max(st.dt_s);
            self.times.push(t);
        }
    }

    /// `caps[k - 1]`: where step `k`'s constraints first block the corridor, less the margin.
    /// Scanned as far as the profile could be at the horizon's end plus its stopping distance
    /// from there (a cap beyond that is never reached, beyond the horizon included).
    fn fill_caps(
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
            self.envelope.push(*self.envelope.last().expect("envelope"));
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

    fn forward(
        &mut self,
        v0: f64,
        steps: &(impl ProfileInput + ?Sized),
        limits: &ProfileLimits,
        settings: &ReferenceSpeedSettings,
    ) {
        let comfort = settings.comfort_decel_mps2;
        let full = (-limits.accel_min_mps2).max(comfort);
        let (mut s, mut v) = (0.0, v0);
        for i in 0..steps.len() {
            let dt = steps.step(i).dt_s;
            let a_lo = limits.accel_min_mps2.max(-v / dt);
            let a_hi = limits.accel_max_mps2.max(a_lo);
            let next = |a: f64| (s + v * dt + 0.5 * a * dt * dt, (v + a * dt).max(0.0));
            let safe = |a: f64, decel: f64| {
                let (s1, v1) = next(a);
                v1 <= self.limit_at(s1, comfort) + 1e-9 && self.can_stay_behind(i, s1, v1, decel)
            };
            // The acceleration that meets the speed limit ahead exactly, when that is safe.
            let a_limit = ((self.limit_at(s + v * dt, comfort) - v) / dt).clamp(a_lo, a_hi);
            let a = if safe(a_hi, comfort) {
                a_hi
            } else if safe(a_limit, comfort) {
                bisect(a_limit, a_hi, |a| safe(a, comfort))
            } else if safe(a_lo, comfort) {
                bisect(a_lo, a_limit, |a| safe(a, comfort))
            } else if safe(a_lo, full) {
                bisect(a_lo, a_hi, |a| safe(a, full))
            } else {
                a_lo
            };
            (s, v) = next(a);
            self.positions.push(s);
            self.speeds.push(v.min(limits.speed_max_mps));
        }
    }

    /// Whether a vehicle at `s1` (m) with speed `v1` (m/s) at step index `i` (step `i + 1`) is
    /// behind its cap and, braking at `decel` from there, stays behind every later cap and
    /// behind the cap braking at the assumed lead deceleration from step `i` on (the
    /// safe-distance rule: a lead may start braking at any moment, this one included).
    fn can_stay_behind(&self, i: usize, s1: f64, v1: f64, decel: f64) -> bool {
        let cap = self.caps[i];
        if s1 > cap {
            return false;
        }
        if !cap.is_finite() {
            return true;
        }
        let t1 = self.times[i];
        // (Plus the most a last, clamped step to rest can add to the continuous stop.)
        let slack = 0.5 * decel * self.dt_max * self.dt_max;
        let braking = |tau: f64| braked(s1, v1, decel, tau) + slack;
        for j in i + 1..self.caps.len() {
            if braking(self.times[j] - t1) > self.caps[j] {
                return false;
            }
        }
        self.behind_a_braking_lead(i, s1, v1)
    }

    /// The emergency what-if: braking at the vehicle's full deceleration from `(s1, v1)` at
    /// step index `i` stays behind step `i`'s cap braking at the assumed lead deceleration.
    fn behind_a_braking_lead(&self, i: usize, s1: f64, v1: f64) -> bool {
        let (cap, rate, b, d) = (
            self.caps[i],
            self.cap_rate(i),
            self.lead_decel,
            self.full_decel,
        );
        let slack = 0.5 * d * self.dt_max * self.dt_max;
        let ego = |tau: f64| braked(s1, v1, d, tau) + slack;
        let lead = |tau: f64| braked(cap, rate, b, tau);
        // Both are piecewise quadratic in tau; samples up to the later stop resolve the
        // difference to centimetres.
        let tau_end = (v1 / d).max(rate / b);
        (0..=BRAKING_SAMPLES).all(|j| {
            let tau = tau_end * j as f64 / BRAKING_SAMPLES as f64;
            ego(tau) <= lead(tau) + 1e-9
        })
    }

    /// How fast the cap of step index `i` moves, m/s (≥ 0): towards the next step's cap, or
    /// from the previous one's at the horizon's end; 0 where a neighbour is not finite.
    fn cap_rate(&self, i: usize) -> f64 {
        let n = self.caps.len();
        let (a, b) = if i + 1 < n {
            (i, i + 1)
        } else {
            (i.saturating_sub(1), i)
        };
        if a == b || !self.caps[a].is_finite() || !self.caps[b].is_finite() {
            return 0.0;
        }
        ((self.caps[b] - self.caps[a]) / (self.times[b] - self.times[a])).max(0.0)
    }
}

/// The farthest the profile can be at a time: full acceleration from `v0` up to `speed_max`.
struct Reach {
    v0: f64,
    accel_max: f64,
    speed_max: f64,
}

impl Reach {
    fn speed_at(&self, t: f64) -> f64 {
        (self.v0 + self.accel_max * t).min(self.speed_max.max(self.v0))
    }

    fn at(&self, t: f64) -> f64 {
        if self.accel_max <= 0.0 || self.v0 >= self.speed_max {
            return self.v0 * t;
        }
        let t_top = (self.speed_max - self.v0) / self.accel_max;
        if t <= t_top {
            self.v0 * t + 0.5 * self.accel_max * t * t
        } else {
            self.v0 * t_top + 0.5 * self.accel_max * t_top * t_top + self.speed_max * (t - t_top)
        }
    }
}

/// Where a vehicle at `s` (m) with speed `v` (m/s) is after braking at `decel` (m/s², > 0)
/// for `tau` seconds, coming to rest and staying there.
fn braked(s: f64, v: f64, decel: f64, tau: f64) -> f64 {
    let tau = tau.min(v / decel);
    s + v * tau - 0.5 * decel * tau * tau
}

/// The largest `a` in `[lo, hi]` with `ok(a)`, given `ok(lo)` (monotone: safe below a
/// threshold).
fn bisect(mut lo: f64, mut hi: f64, ok: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.075;
    const N: usize = 30;

    fn limits(lateral: Option<f64>) -> ProfileLimits {
        ProfileLimits {
            speed_max_mps: 50.0,
            accel_max_mps2: 2.5,
            accel_min_mps2: -5.0,
            lateral_accel_max_mps2: lateral,
        }
    }

    /// A straight road along +x sampled where a guess at `v_guess` would be.
    fn samples(v_guess: f64) -> Vec<(f64, CorridorSample)> {
        (1..=N)
            .map(|k| {
                let s = v_guess * DT * k as f64;
                (s, CorridorSample::new(s, 0.0, 0.0, 1.75, 1.75))
            })
            .collect()
    }

    fn profile(
        v0: f64,
        samples: &[(f64, CorridorSample)],
        desired: f64,
        curvature: impl Fn(f64) -> f64,
        constraints: impl Fn(usize) -> Vec<Constraint>,
        lateral: Option<f64>,
    ) -> SpeedProfile {
        let cons: Vec<Vec<Constraint>> = (1..=N).map(constraints).collect();
        let steps: Vec<ProfileStep<'_>> = samples
            .iter()
            .zip(&cons)
            .map(|((s, c), cons)| ProfileStep {
                s_m: *s,
                corridor: c,
                curvature: curvature(*s),
                desired_speed_mps: desired,
                constraints: cons,
                dt_s: DT,
            })
            .collect();
        let mut p = SpeedProfile::default();
        p.compute(
            v0,
            &steps[..],
            &limits(lateral),
            &ReferenceSpeedSettings::default(),
        );
        p
    }

    fn assert_drivable(p: &SpeedProfile, v0: f64) {
        let mut v = v0;
        for &w in p.speeds() {
            let a = (w - v) / DT;
            assert!((-5.0 - 1e-6..=2.5 + 1e-6).contains(&a), "acceleration {a}");
            v = w;
        }
    }

    #[test]
    fn on_a_free_road_the_profile_is_the_desired_speed() {
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, |_| vec![], None);
        assert!(p.speeds().iter().all(|&v| (v - 10.0).abs() < 1e-9));
        let p = profile(4.0, &samples(4.0), 10.0, |_| 0.0, |_| vec![], None);
        // From 4 m/s it accelerates at the vehicle's limit towards 10 m/s.
        assert!((p.speeds()[0] - (4.0 + 2.5 * DT)).abs() < 1e-9);
        assert_drivable(&p, 4.0);
    }

    #[test]
    fn it_stops_short_of_a_stop_line_by_the_margin() {
        // 10 m/s, a line 12 m ahead: comfortable braking needs 25 m, so it brakes harder.
        let line = |_| vec![Constraint::stop_line(12.0, 0.0, 0.0)];
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, line, None);
        assert_drivable(&p, 10.0);
        let last = *p.positions().last().unwrap();
        assert!(last <= 11.5 + 1e-6, "ends at {last}");
        assert!(p.positions().iter().all(|&s| s <= 11.5 + 1e-6));
        assert!(*p.speeds().last().unwrap() < 0.5, "{:?}", p.speeds());
        // A line 60 m ahead: comfortable braking suffices and starts only when needed.
        let far = |_| vec![Constraint::stop_line(60.0, 0.0, 0.0)];
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, far, None);
        let decel = (10.0 - p.speeds()[N - 1]) / (N as f64 * DT);
        assert!(decel <= 2.0 + 1e-6, "{decel}");
        assert!(p.speeds()[0] > 9.9);
    }

    #[test]
    fn behind_a_slower_lead_it_keeps_the_gap_and_can_follow_beyond_the_horizon() {
        // Lead 20 m ahead at 5 m/s, 8 m gap, car at 15 m/s.
        let lead = |k: usize| {
            let x = 20.0 + 5.0 * DT * k as f64;
            vec![Constraint::min_gap_behind(x, 0.0, 0.0, 8.0)]
        };
        let p = profile(15.0, &samples(15.0), 15.0, |_| 0.0, lead, None);
        assert_drivable(&p, 15.0);
        for (k, (&s, &cap)) in p.positions().iter().zip(p.caps()).enumerate() {
            let lead_x = 20.0 + 5.0 * DT * (k + 1) as f64;
            assert!(
                (cap - (lead_x - 8.0 - 0.5)).abs() < 1e-3,
                "cap {cap} at {k}"
            );
            assert!(
                s <= cap + 1e-6,
                "position {s} past cap {cap} at step {}",
                k + 1
            );
        }
        // At the end it can still match the lead's speed behind the extrapolated cap.
        let (s, v) = (p.positions()[N - 1], p.speeds()[N - 1]);
        let gap_left = p.caps()[N - 1] - s;
        let closing = (v - 5.0).max(0.0);
        assert!(closing * closing / (2.0 * 5.0) <= gap_left + 1e-6);
    }

    #[test]
    fn it_slows_before_a_bend_too_tight_for_its_lateral_limit() {
        // 20 m/s towards a R = 40 m bend starting 35 m ahead, lateral limit 4 m/s²: 12.65 m/s.
        let kappa = |s: f64| if s > 35.0 { 1.0 / 40.0 } else { 0.0 };
        let v_bend = (4.0f64 * 40.0).sqrt();
        let p = profile(20.0, &samples(20.0), 20.0, kappa, |_| vec![], Some(4.0));
        assert_drivable(&p, 20.0);
        for (&s, &v) in p.positions().iter().zip(p.speeds()) {
            if s > 35.0 + 1.0 {
                assert!(v <= v_bend + 0.05, "{v} at {s}");
            }
        }
        // Without a lateral limit nothing slows it.
        let p = profile(20.0, &samples(20.0), 20.0, kappa, |_| vec![], None);
        assert!(p.speeds().iter().all(|&v| (v - 20.0).abs() < 1e-9));
    }

    #[test]
    fn an_obstacle_that_leaves_room_does_not_cap_progress_but_one_across_the_road_does() {
        let beside = |_| vec![Constraint::keep_out_circle(15.0, 1.0, 1.0)];
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, beside, None);
        assert!(p.caps().iter().all(|c| c.is_infinite()));
        let across = |_| vec![Constraint::keep_out_circle(15.0, 0.0, 3.0)];
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, across, None);
        // It covers the 3.5 m wide corridor from x = 15 - sqrt(9 - 1.75²) = 12.56 m on, and
        // is stopped for where it first reaches into it, at x = 12 m.
        let first = 12.0;
        assert!(
            (p.caps()[0] - (first - 0.5)).abs() < 0.01,
            "{}",
            p.caps()[0]
        );
        assert!(p.positions().iter().all(|&s| s <= first - 0.5 + 1e-6));
    }

    #[test]
    fn a_custom_expression_blocks_where_it_is_violated_across_the_corridor() {
        // x <= 20 written as an expression the planner cannot read as geometry.
        let custom = |_| vec![Constraint::custom(corridor_api::Expr::x() - 20.0)];
        let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, custom, None);
        assert!((p.caps()[0] - 19.5).abs() < 0.01, "{}", p.caps()[0]);
    }
}
