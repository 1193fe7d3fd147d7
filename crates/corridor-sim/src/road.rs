//! Roads: a centre line sampled densely by arc length, with left/right corridor widths.
//! A [`Road`] is a [`DriveableCorridor`]: the higher-level software of the scenarios.

use corridor_api::{CorridorSample, DriveableCorridor};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// One sample of a road's centre line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadPoint {
    /// Arc length from the road's start, m.
    pub s: f64,
    /// Centre point `x`, m.
    pub x: f64,
    /// Centre point `y`, m.
    pub y: f64,
    /// Direction of the centre line, rad.
    pub heading: f64,
    /// Distance to the left boundary, m.
    pub left: f64,
    /// Distance to the right boundary, m.
    pub right: f64,
}

/// Where a point lies relative to a road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Arc length of the closest centre-line point, m (may be < 0 or > length: the road is
    /// extended straight beyond its ends).
    pub s: f64,
    /// Signed lateral offset from the centre line, m, positive to the left.
    pub lateral: f64,
}

/// A road centre line with corridor widths, sampled at a fixed arc-length spacing.
///
/// Beyond its ends the road continues straight along its first/last heading, with the
/// first/last widths, so a horizon that looks past the end still gets a corridor.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Road {
    points: Vec<RoadPoint>,
    /// Bounding boxes of runs of segments for [`Road::project`], built on first use (derived
    /// from `points`, so neither stored nor compared).
    #[serde(skip)]
    index: OnceLock<Vec<SegmentRun>>,
}

impl PartialEq for Road {
    fn eq(&self, other: &Self) -> bool {
        self.points == other.points
    }
}

/// Consecutive centre-line segments `first..end` (segment `i` joins points `i` and `i + 1`)
/// and the bounding box of their end points, m.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SegmentRun {
    first: usize,
    end: usize,
    min: [f64; 2],
    max: [f64; 2],
}

impl SegmentRun {
    /// Squared distance from `(x, y)` to the box: a lower bound of the squared distance to
    /// every segment of the run.
    fn lower_bound(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(x - self.max[0]).max(0.0);
        let dy = (self.min[1] - y).max(y - self.max[1]).max(0.0);
        dx * dx + dy * dy
    }
}

/// Segments per [`SegmentRun`]: at the 0.1 m spacing a run is 3.2 m of road.
const SEGMENTS_PER_RUN: usize = 32;

/// A polyline of `(x, y)` points, m.
pub type Polyline = Vec<(f64, f64)>;

/// Arc-length spacing of the samples every constructor produces, m.
pub const ROAD_SPACING_M: f64 = 0.1;

/// The smooth ISO 3888-style double-lane-change centre line of Falcone et al. (2007):
/// lateral position `Y(X)` in m at longitudinal position `X` in m. The same expression as
/// `corridor_test_problems::dlc`, which the hand-built corridors of the tests and benchmarks
/// use (a test of this crate checks that both agree bit for bit).
pub fn double_lane_change_y(x: f64) -> f64 {
    let z1 = 2.4 / 25.0 * (x - 27.19) - 1.2;
    let z2 = 2.4 / 21.95 * (x - 56.46) - 1.2;
    4.05 / 2.0 * (1.0 + z1.tanh()) - 5.7 / 2.0 * (1.0 + z2.tanh())
}

impl Road {
    /// A road from centre-line samples (must be at least two, strictly increasing `s`).
    /// Returns `None` when the samples are unusable.
    pub fn from_points(points: Vec<RoadPoint>) -> Option<Self> {
        let ok = points.len() >= 2
            && points.windows(2).all(|w| w[1].s > w[0].s)
            && points.iter().all(|p| {
                [p.s, p.x, p.y, p.heading, p.left, p.right]
                    .iter()
                    .all(|v| v.is_finite())
                    && p.left >= 0.0
                    && p.right >= 0.0
                    && p.left + p.right > 0.0
            });
        ok.then_some(Self {
            points,
            index: OnceLock::new(),
        })
    }

    /// A centre line given as a parametric curve `t -> (x, y)` for `t` in `[0, 1]`, resampled
    /// at [`ROAD_SPACING_M`] by arc length, with constant widths.
    fn from_curve(curve: impl Fn(f64) -> (f64, f64), left: f64, right: f64) -> Option<Self> {
        // Dense polyline first, then resample by arc length.
        const DENSE: usize = 20_000;
        let dense: Vec<(f64, f64)> = (0..=DENSE)
            .map(|i| curve(i as f64 / DENSE as f64))
            .collect();
        let mut cumulative = Vec::with_capacity(dense.len());
        let mut s = 0.0;
        cumulative.push(0.0);
        for w in dense.windows(2) {
            s += ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
            cumulative.push(s);
        }
        let length = s;
        if length.is_nan() || length <= ROAD_SPACING_M {
            return None;
        }
        let count = (length / ROAD_SPACING_M).floor() as usize + 1;
        let mut points = Vec::with_capacity(count + 1);
        let mut j = 0;
        for i in 0..=count {
            let target = (i as f64 * ROAD_SPACING_M).min(length);
            while j + 2 < dense.len() && cumulative[j + 1] < target {
                j += 1;
            }
            let seg = cumulative[j + 1] - cumulative[j];
            let f = if seg > 0.0 {
                ((target - cumulative[j]) / seg).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a, b) = (dense[j], dense[j + 1]);
            let heading = (b.1 - a.1).atan2(b.0 - a.0);
            points.push(RoadPoint {
                s: target,
                x: a.0 + f * (b.0 - a.0),
                y: a.1 + f * (b.1 - a.1),
                heading,
                left,
                right,
            });
            if target >= length {
                break;
            }
        }
        points.dedup_by(|b, a| b.s <= a.s);
        Self::from_points(points)
    }

    /// A straight road from `(x0, y0)` along `heading` (rad), `length` m long.
    pub fn straight(
        x0: f64,
        y0: f64,
        heading: f64,
        length: f64,
        left: f64,
        right: f64,
    ) -> Option<Self> {
        let (sn, cs) = heading.sin_cos();
        Self::from_curve(
            |t| (x0 + cs * t * length, y0 + sn * t * length),
            left,
            right,
        )
    }

    /// The double-lane-change road: centre line [`double_lane_change_y`] for `X` in
    /// `[0, length]` (m), starting at the origin heading along `+x`.
    pub fn double_lane_change(length: f64, left: f64, right: f64) -> Option<Self> {
        Self::from_curve(
            |t| (t * length, double_lane_change_y(t * length)),
            left,
            right,
        )
    }

    /// A road that runs `straight` m along `+x` from the origin, then turns left along a
    /// circular arc of `radius` m through `angle` rad, then runs `straight` m again.
    pub fn curve(straight: f64, radius: f64, angle: f64, left: f64, right: f64) -> Option<Self> {
        if !(radius > 0.0 && straight >= 0.0 && angle.is_finite()) {
            return None;
        }
        let arc = radius * angle.abs();
        let total = 2.0 * straight + arc;
        let sign = angle.signum();
        Self::from_curve(
            |t| {
                let s = t * total;
                if s <= straight {
                    (s, 0.0)
                } else if s <= straight + arc {
                    let phi = (s - straight) / radius;
                    (
                        straight + radius * phi.sin(),
                        sign * radius * (1.0 - phi.cos()),
                    )
                } else {
                    let (ex, ey) = (
                        straight + radius * angle.abs().sin(),
                        sign * radius * (1.0 - angle.abs().cos()),
                    );
                    let d = s - straight - arc;
                    (ex + d * angle.cos(), ey + d * angle.sin())
                }
            },
            left,
            right,
        )
    }

    /// The centre-line samples.
    pub fn points(&self) -> &[RoadPoint] {
        &self.points
    }

    /// Length of the sampled centre line, m.
    pub fn length(&self) -> f64 {
        self.points[self.points.len() - 1].s - self.points[0].s
    }

    /// The centre-line point at arc length `s` (m), interpolated; straight extension beyond the ends.
    pub fn at(&self, s: f64) -> RoadPoint {
        let first = self.points[0];
        let last = self.points[self.points.len() - 1];
        let extend = |p: RoadPoint, d: f64| {
            let (sn, cs) = p.heading.sin_cos();
            RoadPoint {
                s: p.s + d,
                x: p.x + d * cs,
                y: p.y + d * sn,
                ..p
            }
        };
        if s <= first.s {
            return extend(first, s - first.s);
        }
        if s >= last.s {
            return extend(last, s - last.s);
        }
        let i = self
            .points
            .partition_point(|p| p.s <= s)
            .saturating_sub(1)
            .min(self.points.len() - 2);
        let (a, b) = (self.points[i], self.points[i + 1]);
        let f = (s - a.s) / (b.s - a.s);
        let dh = wrap_angle(b.heading - a.heading);
        RoadPoint {
            s,
            x: a.x + f * (b.x - a.x),
            y: a.y + f * (b.y - a.y),
            heading: a.heading + f * dh,
            left: a.left + f * (b.left - a.left),
            right: a.right + f * (b.right - a.right),
        }
    }

    /// Curvature of the centre line at arc length `s`, 1/m (positive turning left): the
    /// heading change over 1 m centred on `s`, 0 on the straight extensions.
    pub fn curvature(&self, s: f64) -> f64 {
        const H: f64 = 0.5;
        corridor_api::wrap_angle(self.at(s + H).heading - self.at(s - H).heading) / (2.0 * H)
    }

    /// Projects `(x, y)` onto the centre line (closest point over all segments and the two
    /// straight extensions; of equally close segments the first).
    ///
    /// Exact, and the same result as comparing every segment, but only the segments of runs
    /// whose bounding box is not farther than the best segment found so far are compared
    /// (on a 200 m road about 100 of 2,000).
    pub fn project(&self, x: f64, y: f64) -> Projection {
        let n = self.points.len();
        let last = n - 2;
        let runs = self.index.get_or_init(|| self.segment_runs());
        // (distance², segment, s, lateral): the first segment of the smallest distance wins.
        let mut best = (f64::INFINITY, usize::MAX, 0.0, 0.0);
        let consider = |best: &mut (f64, usize, f64, f64), i: usize| {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let t_min = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let t_max = if i == last { f64::INFINITY } else { 1.0 };
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let len2 = dx * dx + dy * dy;
            if len2 <= 0.0 {
                return;
            }
            let t = (((x - a.x) * dx + (y - a.y) * dy) / len2).clamp(t_min, t_max);
            let (px, py) = (a.x + t * dx, a.y + t * dy);
            let d2 = (x - px).powi(2) + (y - py).powi(2);
            if d2 < best.0 || (d2 == best.0 && i < best.1) {
                let len = len2.sqrt();
                let lateral = (dx * (y - a.y) - dy * (x - a.x)) / len;
                *best = (d2, i, a.s + t * len, lateral);
            }
        };
        // The two extensions are unbounded, so no box holds them: always compared.
        consider(&mut best, 0);
        consider(&mut best, last);
        // The nearest run first (a tight bound), then every run that may hold a closer or an
        // equally close earlier segment.
        let nearest = runs
            .iter()
            .enumerate()
            .map(|(r, run)| (run.lower_bound(x, y), r))
            .fold((f64::INFINITY, usize::MAX), |acc, v| {
                if v.0 < acc.0 {
                    v
                } else {
                    acc
                }
            });
        if let Some(run) = runs.get(nearest.1) {
            for i in run.first..run.end {
                consider(&mut best, i);
            }
        }
        for (r, run) in runs.iter().enumerate() {
            if r != nearest.1 && run.lower_bound(x, y) <= best.0 {
                for i in run.first..run.end {
                    consider(&mut best, i);
                }
            }
        }
        Projection {
            s: best.2,
            lateral: best.3,
        }
    }

    /// The inner segments (all but the first and the last, which extend to infinity) in runs
    /// of [`SEGMENTS_PER_RUN`].
    fn segment_runs(&self) -> Vec<SegmentRun> {
        let inner = 1..self.points.len().saturating_sub(2);
        inner
            .clone()
            .step_by(SEGMENTS_PER_RUN)
            .map(|first| {
                let end = (first + SEGMENTS_PER_RUN).min(inner.end);
                let mut run = SegmentRun {
                    first,
                    end,
                    min: [f64::INFINITY; 2],
                    max: [f64::NEG_INFINITY; 2],
                };
                for p in &self.points[first..=end] {
                    run.min = [run.min[0].min(p.x), run.min[1].min(p.y)];
                    run.max = [run.max[0].max(p.x), run.max[1].max(p.y)];
                }
                run
            })
            .collect()
    }

    /// The corridor boundaries as polylines `(left, right)` of `(x, y)` points, for plotting.
    pub fn boundary_polylines(&self) -> (Polyline, Polyline) {
        self.points
            .iter()
            .map(|p| {
                let (sn, cs) = p.heading.sin_cos();
                (
                    (p.x - sn * p.left, p.y + cs * p.left),
                    (p.x + sn * p.right, p.y - cs * p.right),
                )
            })
            .unzip()
    }
}

pub use corridor_api::wrap_angle;

impl DriveableCorridor for Road {
    /// Projects `(x, y)` onto the centre line and returns the corridor `s` m further along it.
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample {
        let p = self.project(x, y);
        let c = self.at(p.s + s);
        CorridorSample::new(c.x, c.y, c.heading, c.left, c.right)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// [`Road::project`] by comparing every segment (what it did before the index).
    fn project_by_scan(road: &Road, x: f64, y: f64) -> Projection {
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let n = road.points.len();
        for i in 0..n - 1 {
            let (a, b) = (road.points[i], road.points[i + 1]);
            let t_min = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let t_max = if i == n - 2 { f64::INFINITY } else { 1.0 };
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let len2 = dx * dx + dy * dy;
            let t = (((x - a.x) * dx + (y - a.y) * dy) / len2).clamp(t_min, t_max);
            let (px, py) = (a.x + t * dx, a.y + t * dy);
            let d2 = (x - px).powi(2) + (y - py).powi(2);
            if d2 < best.0 {
                let len = len2.sqrt();
                best = (d2, a.s + t * len, (dx * (y - a.y) - dy * (x - a.x)) / len);
            }
        }
        Projection {
            s: best.1,
            lateral: best.2,
        }
    }

    proptest::proptest! {
        /// The indexed projection is bit for bit the scan's: anywhere around a straight road,
        /// the lane change and a hairpin (where two far apart parts of the road are equally
        /// close to points between them), on the centre line's samples too.
        #[test]
        fn projection_matches_the_scan_of_every_segment(
            u in -0.2f64..1.2,
            off in -40.0f64..40.0,
            on_sample in proptest::bool::ANY,
        ) {
            let roads = [
                Road::straight(3.0, -2.0, 0.4, 120.0, 2.0, 2.0).unwrap(),
                Road::double_lane_change(200.0, 2.5, 2.5).unwrap(),
                Road::curve(30.0, 10.0, std::f64::consts::PI, 2.0, 2.0).unwrap(),
            ];
            for road in &roads {
                let k = ((u.clamp(0.0, 1.0) * (road.points.len() - 1) as f64) as usize)
                    .min(road.points.len() - 1);
                let p = road.points[k];
                let (x, y) = if on_sample {
                    (p.x, p.y)
                } else {
                    let q = road.at(p.s + (u - u.clamp(0.0, 1.0)) * road.length());
                    let (sn, cs) = q.heading.sin_cos();
                    (q.x - sn * off, q.y + cs * off)
                };
                let fast = road.project(x, y);
                let scan = project_by_scan(road, x, y);
                proptest::prop_assert_eq!(fast.s.to_bits(), scan.s.to_bits(), "s at ({}, {})", x, y);
                proptest::prop_assert_eq!(
                    fast.lateral.to_bits(),
                    scan.lateral.to_bits(),
                    "lateral at ({}, {})",
                    x,
                    y
                );
            }
        }
    }

    #[test]
    fn straight_road_projection_and_extension() {
        let road = Road::straight(0.0, 0.0, 0.0, 100.0, 2.5, 2.5).unwrap();
        assert_abs_diff_eq!(road.length(), 100.0, epsilon = 1e-9);
        let p = road.project(42.0, 1.5);
        assert_abs_diff_eq!(p.s, 42.0, epsilon = 1e-9);
        assert_abs_diff_eq!(p.lateral, 1.5, epsilon = 1e-9);
        let beyond = road.driveable_corridor(99.0, -0.5, 10.0);
        assert_abs_diff_eq!(beyond.center_x, 109.0, epsilon = 1e-9);
        assert_abs_diff_eq!(beyond.center_y, 0.0, epsilon = 1e-9);
        let before = road.project(-5.0, 0.0);
        assert_abs_diff_eq!(before.s, -5.0, epsilon = 1e-9);
    }

    #[test]
    fn double_lane_change_follows_the_formula() {
        let road = Road::double_lane_change(120.0, 2.5, 2.5).unwrap();
        for x in [0.0, 20.0, 35.0, 50.0, 70.0, 110.0] {
            let y = double_lane_change_y(x);
            let p = road.project(x, y);
            assert!(p.lateral.abs() < 1e-3, "x {x}: lateral {}", p.lateral);
            let c = road.at(p.s);
            assert_abs_diff_eq!(c.x, x, epsilon = 2e-3);
        }
        // The path's lateral extent is the classic 3.5 m-ish shift.
        let max_y = road.points().iter().map(|p| p.y).fold(f64::MIN, f64::max);
        assert!(max_y > 3.4 && max_y < 4.1, "{max_y}");
    }

    #[test]
    fn curve_has_the_right_radius() {
        let road = Road::curve(20.0, 30.0, std::f64::consts::FRAC_PI_2, 2.0, 2.0).unwrap();
        let mid = road.at(20.0 + 30.0 * std::f64::consts::FRAC_PI_4);
        let r = ((mid.x - 20.0).powi(2) + (mid.y - 30.0).powi(2)).sqrt();
        assert_abs_diff_eq!(r, 30.0, epsilon = 1e-3);
        assert_abs_diff_eq!(mid.heading, std::f64::consts::FRAC_PI_4, epsilon = 1e-2);
        let end = road.at(road.length());
        assert_abs_diff_eq!(end.heading, std::f64::consts::FRAC_PI_2, epsilon = 1e-2);
        // Left of the road on the arc is towards its centre.
        let p = road.project(
            20.0 + 28.0 * (std::f64::consts::FRAC_PI_4).sin(),
            30.0 - 28.0 * (std::f64::consts::FRAC_PI_4).cos(),
        );
        assert_abs_diff_eq!(p.lateral, 2.0, epsilon = 1e-2);
    }

    #[test]
    fn bad_geometry_is_refused() {
        assert!(Road::straight(0.0, 0.0, 0.0, 0.0, 1.0, 1.0).is_none());
        assert!(Road::straight(0.0, 0.0, f64::NAN, 10.0, 1.0, 1.0).is_none());
        assert!(Road::straight(0.0, 0.0, 0.0, 10.0, -1.0, 1.0).is_none());
        assert!(Road::curve(10.0, -1.0, 1.0, 1.0, 1.0).is_none());
    }
}
