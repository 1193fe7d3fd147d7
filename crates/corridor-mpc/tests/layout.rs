//! The layout's index helpers partition the variables and the rows as documented.

use corridor_mpc::{CorridorPoint, Layout, RowKind};

#[test]
fn variables_and_rows_are_partitioned_in_the_documented_order() {
    let counts = [0, 2, 0, 1];
    let l = Layout::new(4, 4, 2, &counts);
    assert_eq!(l.num_variables(), 4 * 6 + 4);
    assert_eq!(l.num_constraints(), 4 + 16 + 8 + 3);
    // w = [z0, u0, z1, u1, ..., z4]: every index once.
    let mut seen = vec![0; l.num_variables()];
    for k in 0..=4 {
        l.state_range(k).for_each(|i| seen[i] += 1);
        if k < 4 {
            assert_eq!(l.control_index(k), l.state_index(k) + 4);
            l.control_range(k).for_each(|i| seen[i] += 1);
        }
    }
    assert!(seen.iter().all(|&c| c == 1));
    // Rows: initial, dynamics, corridor, user, each once, and row_kind agrees.
    let mut kinds = Vec::new();
    kinds.extend(l.initial_rows().map(|r| (r, RowKind::Initial { i: r })));
    for k in 0..4 {
        kinds.extend(
            l.dynamics_rows(k)
                .enumerate()
                .map(|(i, r)| (r, RowKind::Dynamics { k, i })),
        );
    }
    for k in 1..=4 {
        kinds.extend(l.corridor_rows(k).enumerate().map(|(side, r)| {
            let point = CorridorPoint::ReferencePoint;
            (r, RowKind::Corridor { k, side, point })
        }));
    }
    for k in 1..=4 {
        assert_eq!(l.user_rows(k).len(), counts[k - 1]);
        kinds.extend(
            l.user_rows(k)
                .enumerate()
                .map(|(index, r)| (r, RowKind::User { k, index })),
        );
    }
    assert_eq!(kinds.len(), l.num_constraints());
    for (expect_row, (row, kind)) in kinds.into_iter().enumerate() {
        assert_eq!(row, expect_row);
        assert_eq!(l.row_kind(row), Some(kind));
    }
    assert_eq!(l.row_kind(l.num_constraints()), None);
    assert_eq!(l.user_counts().collect::<Vec<_>>(), counts);
}

#[test]
fn out_of_range_steps_give_empty_ranges_not_panics() {
    let l = Layout::new(3, 4, 2, &[1, 1, 1]);
    assert!(l.corridor_rows(0).is_empty() && l.corridor_rows(4).is_empty());
    assert!(l.user_rows(0).is_empty() && l.user_rows(9).is_empty());
    assert!(l.dynamics_rows(3).is_empty());
    let mut out = vec![0.0; 3];
    assert!(!l.shift_guess(&[0.0; 3], &mut out));
}

#[test]
fn model_rows_follow_every_other_row() {
    let counts = [1, 0, 2];
    let plain = Layout::new(3, 4, 2, &counts);
    let l = plain.clone().with_model_rows(true, true);
    // The rows of the plain layout keep their indices; the model rows come after them.
    assert_eq!(l.all_user_rows(), plain.all_user_rows());
    assert_eq!(l.num_constraints(), plain.num_constraints() + 9);
    assert_eq!(
        l.all_lateral_accel_rows(),
        plain.num_constraints()..plain.num_constraints() + 6
    );
    assert_eq!(
        l.all_steer_rate_rows().start,
        l.all_lateral_accel_rows().end
    );
    assert_eq!(l.all_model_rows().end, l.num_constraints());
    for k in 0..3 {
        let lat = l.lateral_accel_rows(k);
        assert_eq!(lat.len(), 2);
        assert_eq!(
            l.row_kind(lat.start),
            Some(RowKind::LateralAccel { k, end: false })
        );
        assert_eq!(
            l.row_kind(lat.start + 1),
            Some(RowKind::LateralAccel { k, end: true })
        );
        let rate = l.steer_rate_row(k).unwrap();
        assert_eq!(l.row_kind(rate), Some(RowKind::SteerRate { k }));
    }
    assert!(l.lateral_accel_rows(3).is_empty());
    assert_eq!(l.row_kind(l.num_constraints()), None);
    // One kind only, or none: no rows for a limit the vehicle does not have.
    let lat_only = plain.clone().with_model_rows(true, false);
    assert!(lat_only.all_steer_rate_rows().is_empty() && lat_only.steer_rate_row(0).is_none());
    assert_eq!(lat_only.num_constraints(), plain.num_constraints() + 6);
    assert_eq!(plain.clone().with_model_rows(false, false), plain);
    assert!(plain.all_model_rows().is_empty() && plain.lateral_accel_rows(0).is_empty());
}

#[test]
fn the_body_outline_has_four_corridor_rows_per_step_and_the_user_rows_follow() {
    let counts = [1, 0, 2];
    let l = Layout::new(3, 4, 2, &counts).with_corridor_points_per_side(2);
    let point = Layout::new(3, 4, 2, &counts);
    assert_eq!(l.num_constraints(), point.num_constraints() + 2 * 3);
    assert_eq!(l.corridor_rows(2).len(), 4);
    assert_eq!(l.all_corridor_rows().end, l.all_user_rows().start);
    use CorridorPoint::{FrontCorner, RearCorner};
    let expected = [
        (0, FrontCorner),
        (0, RearCorner),
        (1, FrontCorner),
        (1, RearCorner),
    ];
    for (row, (side, point)) in l.corridor_rows(2).zip(expected) {
        assert_eq!(
            l.row_kind(row),
            Some(RowKind::Corridor { k: 2, side, point })
        );
    }
    for k in 1..=3 {
        assert_eq!(l.user_rows(k).len(), counts[k - 1]);
        let first = l.user_rows(k).start;
        if !l.user_rows(k).is_empty() {
            assert_eq!(l.row_kind(first), Some(RowKind::User { k, index: 0 }));
        }
    }
    // Back to the reference point: the layout it started from.
    assert_eq!(l.with_corridor_points_per_side(1), point);
    let text = RowKind::Corridor {
        k: 3,
        side: 1,
        point: RearCorner,
    }
    .to_string();
    assert_eq!(
        text,
        "corridor right boundary at the body's rear right corner at step k = 3"
    );
}
