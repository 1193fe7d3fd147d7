//! The forward pass: step by step, the largest acceleration from which the profile can still
//! keep every limit and cap, preferring what a careful driver does.
//!
//! Each step's acceleration comes from the first of these tiers that has one:
//!
//! 1. **comfortable**: within the comfort jerk of the last acceleration, and from the step's
//!    end a braking that builds up at the comfort jerk to the comfort deceleration keeps every
//!    speed limit and stays behind every cap (the last one extrapolated past the horizon, the
//!    present one braking at the comfort deceleration from now on), and the emergency what-if
//!    holds;
//! 2. **over a speed limit** that cannot be met comfortably: brake towards the comfort
//!    deceleration as fast as the comfort jerk allows, caps and emergency still kept;
//! 3. **caps need more**: brake harder by the comfort jerk (the comfortable braking what-if
//!    holds the present deceleration once it exceeds the comfort one, so this stops as soon
//!    as holding it is enough), the emergency what-if kept;
//! 4. **emergency**: the largest acceleration for which the vehicle's full braking, started
//!    at once, still stays behind every cap and behind a lead braking at
//!    [`ReferenceSpeedSettings::lead_decel_mps2`].

use super::braking::{bisect, braked, Braking};
use super::corridor::Limit;
use super::{ProfileInput, ProfileLimits, ReferenceSpeedSettings, SpeedProfile};

/// Samples of a braking what-if against a moving cap.
const BRAKING_SAMPLES: usize = 16;
/// Samples of a braking what-if's ramp against the speed limits.
const RAMP_SAMPLES: usize = 8;

/// Where the profile is at the start of a step.
#[derive(Clone, Copy, Debug)]
struct Kinematics {
    /// Arc length, m.
    s: f64,
    /// Speed, m/s.
    v: f64,
}

/// The accelerations one step may use, m/s².
#[derive(Clone, Copy, Debug)]
struct Window {
    /// The vehicle's full braking, or what brings it to rest within the step.
    min: f64,
    /// Within the comfort jerk of the previous acceleration and no harder than a soft stop
    /// allows (inside the vehicle's range).
    lo: f64,
    hi: f64,
}

/// The comfort limits a careful driver keeps, m/s² and m/s³.
#[derive(Clone, Copy, Debug)]
struct Comfort {
    decel: f64,
    jerk: f64,
}

impl SpeedProfile {
    pub(super) fn forward(
        &mut self,
        v0: f64,
        a0: f64,
        steps: &(impl ProfileInput + ?Sized),
        limits: &ProfileLimits,
        settings: &ReferenceSpeedSettings,
    ) {
        let comfort = Comfort {
            decel: settings.comfort_decel_mps2,
            jerk: settings.comfort_jerk_mps3,
        };
        let (mut at, mut a_prev) = (Kinematics { s: 0.0, v: v0 }, a0);
        for i in 0..steps.len() {
            let dt = steps.step(i).dt_s;
            let min = limits.accel_min_mps2.max(-at.v / dt);
            let max = limits.accel_max_mps2.max(min);
            // Braking eased off at the comfort jerk by the time the vehicle comes to rest
            // (a soft stop) is at most `sqrt(2 j v)`.
            let soft_stop = -(2.0 * comfort.jerk * at.v).sqrt();
            let lo = (a_prev - comfort.jerk * dt).max(soft_stop).clamp(min, max);
            let hi = (a_prev + comfort.jerk * dt).clamp(lo, max);
            let window = Window { min, lo, hi };
            let a = self.choose(i, at, dt, window, comfort);
            at = advance(at, a, dt);
            a_prev = a;
            self.positions.push(at.s);
            self.speeds.push(at.v.min(limits.speed_max_mps));
            self.accels.push(a);
        }
    }

    /// The acceleration of step index `i` from `at`, by the tiers of the module docs.
    fn choose(&self, i: usize, at: Kinematics, dt: f64, w: Window, comfort: Comfort) -> f64 {
        let end = |a: f64| (advance(at, a, dt), a);
        // What must hold in any case: the vehicle's own speed limits and the emergency what-if.
        let hard = |a: f64| {
            let (k, _) = end(a);
            k.v <= self.limit_at(k.s, Limit::Hard) + 1e-9 && self.emergency_holds(i, k)
        };
        let kept = |a: f64| {
            let (k, a) = end(a);
            hard(a) && self.caps_kept_comfortably(i, k, a, comfort)
        };
        let all = |a: f64| {
            let (k, a) = end(a);
            kept(a) && self.limits_kept_comfortably(k, a, comfort)
        };
        if all(w.hi) {
            return w.hi;
        }
        if all(w.lo) {
            return bisect(w.lo, w.hi, all);
        }
        if kept(w.lo) {
            let towards = (-comfort.decel).clamp(w.lo, w.hi);
            return if kept(towards) {
                towards
            } else {
                bisect(w.lo, towards, kept)
            };
        }
        if hard(w.lo) {
            return w.lo;
        }
        if hard(w.min) {
            return bisect(w.min, w.lo, hard);
        }
        // Nothing holds any more (a cap closer than full braking reaches): brake fully.
        w.min
    }

    /// Whether braking comfortably from `k` (reached with acceleration `a`) keeps every speed
    /// limit: at the ramp's samples and its end (after which the held deceleration is at
    /// least the comfort one, the envelope's).
    fn limits_kept_comfortably(&self, k: Kinematics, a: f64, comfort: Comfort) -> bool {
        let ok = |s: f64, v: f64| v <= self.limit_at(s, Limit::Desired) + 1e-9;
        if !ok(k.s, k.v) {
            return false;
        }
        let b = Braking::new(k.s, k.v, a, comfort.decel, comfort.jerk);
        (1..=RAMP_SAMPLES).all(|m| {
            let (s, v) = b.at(b.ramp() * m as f64 / RAMP_SAMPLES as f64);
            ok(s, v)
        })
    }

    /// Whether, from `k` at the end of step index `i` (reached with acceleration `a`), braking
    /// comfortably stays behind every later cap and behind the last cap extrapolated past the
    /// horizon with its own speed and deceleration.
    fn caps_kept_comfortably(&self, i: usize, k: Kinematics, a: f64, comfort: Comfort) -> bool {
        if k.s > self.caps[i] {
            return false;
        }
        let b = Braking::new(k.s, k.v, a, comfort.decel, comfort.jerk);
        let t1 = self.times[i];
        let slack = 0.5 * comfort.decel.max(-a) * self.dt_max * self.dt_max;
        if !self.behind_later_caps(i, &b, slack) {
            return false;
        }
        // A lead may start braking now as a careful driver would: a comfortable braking must
        // still stay behind it. Past the horizon, the last cap goes on as it moves at its end.
        let now = MovingCap {
            cap: self.caps[i],
            rate: self.cap_rate(i),
            decel: self.cap_decel(i).max(comfort.decel),
        };
        let n = self.caps.len() - 1;
        let last = MovingCap {
            cap: self.caps[n],
            rate: self.cap_rate(n),
            decel: self.cap_decel(n),
        };
        now.stays_ahead_of(&b, 0.0, slack) && last.stays_ahead_of(&b, self.times[n] - t1, slack)
    }

    /// Whether the vehicle at `k` at the end of step index `i` is behind its cap and, braking
    /// fully from there, stays behind every later cap and behind the cap braking at the
    /// assumed lead deceleration from step `i` on (the safe-distance rule: a lead may start
    /// braking at any moment, this one included).
    fn emergency_holds(&self, i: usize, k: Kinematics) -> bool {
        let cap = self.caps[i];
        if k.s > cap {
            return false;
        }
        if !cap.is_finite() {
            return true;
        }
        let d = self.full_decel;
        // Full braking at once: no build-up.
        let full = Braking::new(k.s, k.v, 0.0, d, f64::INFINITY);
        // (Plus the most a last, clamped step to rest can add to the continuous stop.)
        let slack = 0.5 * d * self.dt_max * self.dt_max;
        if !self.behind_later_caps(i, &full, slack) {
            return false;
        }
        let braking = |tau: f64| full.at(tau).0 + slack;
        let (rate, b) = (self.cap_rate(i), self.lead_decel.max(self.cap_decel(i)));
        let lead = |tau: f64| braked(cap, rate, b, tau);
        // Both are piecewise quadratic in tau; samples up to the later stop resolve the
        // difference to centimetres.
        let tau_end = (k.v / d).max(rate / b);
        (0..=BRAKING_SAMPLES).all(|j| {
            let tau = tau_end * j as f64 / BRAKING_SAMPLES as f64;
            braking(tau) <= lead(tau) + 1e-9
        })
    }

    /// Whether braking `b`, started at the end of step index `i`, stays `slack` (m) behind
    /// every later step's cap.
    fn behind_later_caps(&self, i: usize, b: &Braking, slack: f64) -> bool {
        let t1 = self.times[i];
        (i + 1..self.caps.len()).all(|j| b.at(self.times[j] - t1).0 + slack <= self.caps[j])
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

    /// How hard the cap of step index `i` brakes, m/s² (≥ 0; 0 where it does not slow down or
    /// a neighbour is not finite): the second difference over the three steps around it.
    fn cap_decel(&self, i: usize) -> f64 {
        let n = self.caps.len();
        if n < 3 {
            return 0.0;
        }
        let mid = i.clamp(1, n - 2);
        let (a, b, c) = (self.caps[mid - 1], self.caps[mid], self.caps[mid + 1]);
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return 0.0;
        }
        let (h0, h1) = (
            self.times[mid] - self.times[mid - 1],
            self.times[mid + 1] - self.times[mid],
        );
        let accel = 2.0 * ((c - b) / h1 - (b - a) / h0) / (h0 + h1);
        (-accel).max(0.0)
    }
}

/// A cap moving on from one step: a lead at `cap` (m) driving at `rate` (m/s) and braking at
/// `decel` (m/s², ≥ 0) until it stops.
struct MovingCap {
    cap: f64,
    rate: f64,
    decel: f64,
}

impl MovingCap {
    fn at(&self, tau: f64) -> f64 {
        if self.decel > 0.0 {
            braked(self.cap, self.rate, self.decel, tau)
        } else {
            self.cap + self.rate * tau
        }
    }

    /// Whether braking `b` stays behind it (by `slack`, m), the cap starting `from` seconds
    /// into the braking. Sampled up to the braking's stop, after which the cap only moves
    /// away; true for a cap that is not finite.
    fn stays_ahead_of(&self, b: &Braking, from: f64, slack: f64) -> bool {
        if !self.cap.is_finite() {
            return true;
        }
        let until = (b.stop_time() - from).max(0.0);
        (0..=BRAKING_SAMPLES).all(|m| {
            let tau = until * m as f64 / BRAKING_SAMPLES as f64;
            b.at(from + tau).0 + slack <= self.at(tau) + 1e-9
        })
    }
}

/// Where the profile is after `dt` seconds at acceleration `a` (coming to rest at most).
fn advance(at: Kinematics, a: f64, dt: f64) -> Kinematics {
    Kinematics {
        s: at.s + at.v * dt + 0.5 * a * dt * dt,
        v: (at.v + a * dt).max(0.0),
    }
}
