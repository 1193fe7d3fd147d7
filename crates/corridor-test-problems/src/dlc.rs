//! The double-lane-change centre line of Falcone et al. (2007), the road of the paper's
//! double-lane-change scenario, for every test, example and benchmark that builds that
//! corridor by hand. The simulated road (`corridor_sim::road::double_lane_change_y`, in a
//! published crate, which cannot depend on these unpublished fixtures) evaluates the same
//! expression; a corridor-sim test checks that both agree bit for bit. Plain `f64`
//! arithmetic, no dependencies (available without the feature `problems`).

/// One point of the centre line at a longitudinal position `X`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentreLinePoint {
    /// Lateral position `Y(X)`, m.
    pub y: f64,
    /// Slope `dY/dX` (the heading is its arctangent), dimensionless.
    pub slope: f64,
}

/// The smooth ISO 3888-style double-lane-change centre line at longitudinal position `x`
/// (m): its lateral position and slope.
pub fn double_lane_change(x: f64) -> CentreLinePoint {
    let z1 = 2.4 / 25.0 * (x - 27.19) - 1.2;
    let z2 = 2.4 / 21.95 * (x - 56.46) - 1.2;
    let y = 4.05 / 2.0 * (1.0 + z1.tanh()) - 5.7 / 2.0 * (1.0 + z2.tanh());
    let slope = 4.05 / 2.0 * (2.4 / 25.0) / z1.cosh().powi(2)
        - 5.7 / 2.0 * (2.4 / 21.95) / z2.cosh().powi(2);
    CentreLinePoint { y, slope }
}

/// The lateral position `Y(X)` of [`double_lane_change`] alone, m.
pub fn double_lane_change_y(x: f64) -> f64 {
    double_lane_change(x).y
}
