//! The planner's NLP under the paper formulation (speed term `(v - v_des)^2`, hard corridor,
//! paper weights) on a straight road with the way ahead closed by a half-plane `x <= x_max`
//! (a stopped lead car's minimum gap, or a stop line), started from the straight-braking
//! guess. Every point of the guess's symmetry line `y = 0` has symmetric derivatives, so an
//! SQP iterate started on it stays on it and converges to the straight stationary point:
//! a saddle, since swerving lengthens the path behind the half-plane and so keeps more speed.
//! Started exactly on the line, Ipopt does not leave it either (the symmetry is exact); from
//! the guess nudged 1e-6 m sideways it reaches the swerving minimum, which is the reference:
//! full SQP with the second-order test, from the exact straight guess, must reach that
//! objective to 1e-6.
mod common;

use common::relative;
use corridor_api::{Constraint, CorridorSample, State};
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_models::{rk4_step, KinematicBicycle};
use corridor_mpc::{KinematicTranscription, ProblemData, PAPER_DT, PAPER_HORIZON};
use corridor_nlp::{NlpSolver, SolveStatus};
use corridor_sqp::{verify_second_order, SecondOrder, SqpSettings, SqpSolver};

/// A straight 7 m wide road along `X`.
fn straight(x: f64, _y: f64, s: f64) -> CorridorSample {
    CorridorSample::new(x + s, 0.0, 0.0, 3.5, 3.5)
}

/// Which half-plane closes the road.
#[derive(Clone, Copy, Debug)]
enum Ahead {
    /// A stopped car at `x = 25` m, 5 m minimum gap: `x_k <= 20`.
    Lead,
    /// A stop line at `x = 22` m.
    StopLine,
}

/// The problem from `(0, 0)` at 10 m/s heading along the road, with the straight-braking
/// guess: zero steering, the constant deceleration that stops at 14 m, rolled out by the
/// model's own RK4 step (so the guess satisfies the dynamics rows).
fn problem(ahead: Ahead) -> ProblemData {
    let start = State::new(0.0, 0.0, 0.0, 10.0);
    let mut data = ProblemData::on_road(start, &straight, 10.0, PAPER_HORIZON, PAPER_DT, 1.0);
    for step in &mut data.steps {
        step.constraints.push(match ahead {
            Ahead::Lead => Constraint::min_gap_behind(25.0, 0.0, 0.0, 5.0),
            Ahead::StopLine => Constraint::stop_line(22.0, 0.0, 0.0),
        });
    }
    let nlp = KinematicTranscription::new(KinematicBicycle::paper(), &data).expect("valid");
    let layout = nlp.layout().clone();
    let model = KinematicBicycle::paper();
    let mut guess = nlp.initial_guess().to_vec();
    let brake = -(10.0f64 * 10.0) / (2.0 * 14.0);
    let mut z = [0.0, 0.0, 0.0, 10.0];
    for k in 0..=layout.horizon() {
        let zi = layout.state_index(k);
        guess[zi..zi + 4].copy_from_slice(&z);
        if k < layout.horizon() {
            let ui = layout.control_index(k);
            let u = [brake, 0.0];
            guess[ui..ui + 2].copy_from_slice(&u);
            z = rk4_step(&model, &z, &u, PAPER_DT);
        }
    }
    data.initial_guess = Some(guess);
    data
}

#[test]
fn full_sqp_leaves_the_straight_saddle_like_ipopt() {
    for ahead in [Ahead::Lead, Ahead::StopLine] {
        let data = problem(ahead);
        let mut nlp = KinematicTranscription::new(KinematicBicycle::paper(), &data).unwrap();
        // Ipopt from the same guess stays on the symmetry line too (printed below); from the
        // guess nudged 1e-6 m sideways it finds the swerving minimum: the reference.
        let mut ipopt = IpoptSolver::new(IpoptSettings::default()).unwrap();
        let on_line = ipopt.solve(&mut nlp, None).unwrap();
        let mut nudged_data = data.clone();
        nudge(&mut nudged_data, 1e-6);
        let mut nudged =
            KinematicTranscription::new(KinematicBicycle::paper(), &nudged_data).unwrap();
        let reference = ipopt.solve(&mut nudged, None).unwrap();
        assert_eq!(reference.status, SolveStatus::Solved, "{ahead:?}");
        eprintln!(
            "{ahead:?}: Ipopt from the straight guess {:?} f = {} |y| <= {:e}; nudged {:?} f = {} \
             ({} iterations) |y| <= {}",
            on_line.status,
            on_line.objective,
            max_lateral(&nlp, &on_line.x),
            reference.status,
            reference.objective,
            reference.iterations,
            max_lateral(&nlp, &reference.x)
        );

        // Without the test SQP stops on the symmetry line, at a point the independent
        // check shows to be a saddle.
        let plain = SqpSettings {
            second_order: false,
            ..SqpSettings::default()
        };
        let mut sqp = SqpSolver::new(plain).unwrap();
        let straight = sqp.solve(&mut nlp, None).unwrap();
        let y_max = max_lateral(&nlp, &straight.x);
        let verdict = verify_second_order(&mut nlp, &straight).unwrap();
        assert!(
            matches!(verdict, SecondOrder::NegativeCurvature { .. }),
            "{ahead:?}: {verdict:?}"
        );
        eprintln!(
            "{ahead:?}: first-order SQP {:?} f = {} (Ipopt {}), |y| <= {y_max:e}, {verdict:?}",
            straight.status, straight.objective, reference.objective
        );

        let mut sqp = SqpSolver::new(SqpSettings::default()).unwrap();
        let s = sqp.solve(&mut nlp, None).unwrap();
        let report = *sqp.last_report();
        eprintln!(
            "{ahead:?}: SQP {:?} after {} iterations, f = {}, Ipopt f = {} ({} iterations), \
             |y| <= {}, report {report:?}",
            s.status,
            s.iterations,
            s.objective,
            reference.objective,
            reference.iterations,
            max_lateral(&nlp, &s.x)
        );
        assert_eq!(s.status, SolveStatus::Solved, "{ahead:?}");
        assert_eq!(report.second_order, SecondOrder::Verified, "{ahead:?}");
        let rel = relative(s.objective, reference.objective);
        assert!(
            rel <= 1e-6,
            "{ahead:?}: SQP f = {}, Ipopt f = {}, relative {rel:e}",
            s.objective,
            reference.objective
        );
        assert!(
            verify_second_order(&mut nudged, &reference)
                .unwrap()
                .is_verified(),
            "{ahead:?}: Ipopt's solution"
        );
    }
}

/// Moves every guessed state after the first `dy` m sideways.
fn nudge(data: &mut ProblemData, dy: f64) {
    let nlp = KinematicTranscription::new(KinematicBicycle::paper(), data).expect("valid");
    let layout = nlp.layout();
    let guess = data.initial_guess.as_mut().expect("a guess");
    for k in 1..=layout.horizon() {
        guess[layout.state_index(k) + 1] += dy;
    }
}

fn max_lateral(nlp: &KinematicTranscription, x: &[f64]) -> f64 {
    let layout = nlp.layout();
    (0..=layout.horizon())
        .map(|k| x[layout.state_index(k) + 1].abs())
        .fold(0.0, f64::max)
}
