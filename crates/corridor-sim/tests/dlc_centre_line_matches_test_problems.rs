//! The simulated double-lane-change road and the hand-built corridors of the tests and
//! benchmarks (`corridor_test_problems::dlc`) follow the same centre line, bit for bit.

use corridor_sim::road::double_lane_change_y;
use corridor_test_problems::dlc;

#[test]
fn the_road_centre_line_is_the_test_problems_one_bit_for_bit() {
    // Every 1 cm from well before the manoeuvre to well after it, and a few odd points.
    let grid = (-2_000..=20_000).map(|i| f64::from(i) * 0.01);
    let odd = [-1e6, -0.0, 0.0, 27.19, 56.46, 1e6];
    for x in grid.chain(odd) {
        assert_eq!(
            double_lane_change_y(x).to_bits(),
            dlc::double_lane_change_y(x).to_bits(),
            "x = {x}"
        );
    }
}
