//! Braking manoeuvres the profile checks it can still make, in closed form.

/// Bisection steps for the largest safe acceleration (resolution `range / 2^16`).
const BISECTION_STEPS: usize = 16;

/// Braking that builds up at a limited jerk: from position `s` (m), speed `v` (m/s) and
/// acceleration `a` (m/s²) the acceleration falls at `jerk` (m/s³) until the vehicle brakes
/// at `decel` (m/s², > 0), then holds that until rest; braking already harder than `decel` is
/// held as it is. This is what a careful driver can still do from a state without braking
/// harder, or building up the braking faster, than they mean to.
#[derive(Clone, Copy, Debug)]
pub(super) struct Braking {
    s: f64,
    v: f64,
    a: f64,
    jerk: f64,
    /// The deceleration held after the ramp, m/s² (> 0).
    decel: f64,
    /// How long the ramp lasts (it ends early if the vehicle comes to rest in it), s.
    ramp: f64,
    /// Position (m) and speed (m/s) at the ramp's end.
    s_ramp: f64,
    v_ramp: f64,
}

impl Braking {
    /// The manoeuvre from `(s, v, a)` with `decel` (m/s², > 0) and `jerk` (m/s³, > 0;
    /// infinite: the braking starts at once).
    pub(super) fn new(s: f64, v: f64, a: f64, decel: f64, jerk: f64) -> Self {
        let decel = decel.max(-a);
        let v = v.max(0.0);
        let mut ramp = if jerk.is_finite() {
            ((a + decel) / jerk).max(0.0)
        } else {
            0.0
        };
        if ramp > 0.0 {
            // At rest during the ramp where v + a t - jerk t² / 2 = 0.
            let rest = (a + (a * a + 2.0 * jerk * v).max(0.0).sqrt()) / jerk;
            ramp = ramp.min(rest);
        }
        let (s_ramp, v_ramp) = cubic(s, v, a, jerk, ramp);
        Self {
            s,
            v,
            a,
            jerk,
            decel,
            ramp,
            s_ramp,
            v_ramp,
        }
    }

    /// Position (m) and speed (m/s) `tau` seconds (≥ 0) into the manoeuvre.
    pub(super) fn at(&self, tau: f64) -> (f64, f64) {
        if tau <= self.ramp {
            return cubic(self.s, self.v, self.a, self.jerk, tau);
        }
        let tau = (tau - self.ramp).min(self.v_ramp / self.decel);
        (
            self.s_ramp + self.v_ramp * tau - 0.5 * self.decel * tau * tau,
            (self.v_ramp - self.decel * tau).max(0.0),
        )
    }

    /// How long the ramp lasts, s.
    pub(super) fn ramp(&self) -> f64 {
        self.ramp
    }

    /// When the vehicle comes to rest, s from the manoeuvre's start.
    pub(super) fn stop_time(&self) -> f64 {
        self.ramp + self.v_ramp / self.decel
    }
}

/// Position and speed after `t` seconds at acceleration `a - jerk t'` (`t` within the ramp).
fn cubic(s: f64, v: f64, a: f64, jerk: f64, t: f64) -> (f64, f64) {
    if t <= 0.0 {
        return (s, v);
    }
    let jt = if jerk.is_finite() { jerk * t } else { 0.0 };
    (
        s + v * t + 0.5 * a * t * t - jt * t * t / 6.0,
        (v + a * t - 0.5 * jt * t).max(0.0),
    )
}

/// Where a vehicle at `s` (m) with speed `v` (m/s) is after braking at `decel` (m/s², > 0)
/// for `tau` seconds, coming to rest and staying there.
pub(super) fn braked(s: f64, v: f64, decel: f64, tau: f64) -> f64 {
    let tau = tau.min(v / decel);
    s + v * tau - 0.5 * decel * tau * tau
}

/// The largest `a` in `[lo, hi]` with `ok(a)`, given `ok(lo)` (monotone: safe below a
/// threshold).
pub(super) fn bisect(mut lo: f64, mut hi: f64, ok: impl Fn(f64) -> bool) -> f64 {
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

    /// The manoeuvre against a fine forward-Euler simulation of the same jerk law.
    #[test]
    fn braking_matches_a_simulation_of_its_jerk_law() {
        for &(v, a, decel, jerk) in &[
            (15.0, 0.0, 2.0, 2.5),
            (15.0, 2.0, 2.0, 2.5),
            (3.0, -1.0, 2.0, 2.5),
            (0.4, 0.5, 2.0, 2.5),
            (10.0, -3.0, 2.0, 2.5),
            (10.0, 0.0, 5.0, f64::INFINITY),
        ] {
            let b = Braking::new(0.0, v, a, decel, jerk);
            let hold = decel.max(-a);
            let (mut s1, mut v1, mut a1) = (0.0, v, if jerk.is_finite() { a } else { -hold });
            let h = 1e-5;
            let mut t = 0.0;
            while t < b.stop_time() + 1.0 {
                t += h;
                if jerk.is_finite() {
                    a1 = (a1 - jerk * h).max(-hold);
                }
                let v2 = (v1 + a1 * h).max(0.0);
                s1 += 0.5 * (v1 + v2) * h;
                v1 = v2;
                if (t / 0.25).fract() < h / 0.25 {
                    let (s, vv) = b.at(t);
                    assert!(
                        (s - s1).abs() < 1e-3 && (vv - v1).abs() < 1e-3,
                        "v {v} a {a}: at {t} {s} {vv} vs {s1} {v1}"
                    );
                }
            }
            assert!(b.at(b.stop_time()).1.abs() < 1e-9);
        }
    }
}
