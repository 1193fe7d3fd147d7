//! The paper's claim, tested: the same higher-level software drives different vehicles.
//!
//! - The dynamic bicycle's RK4 step, differentiated by our AD, against central differences
//!   (also at low speed, through the kinematic blend).
//! - `MpcTranscription<DynamicBicycle, 8>`: gradient, Jacobian and Hessian of the Lagrangian
//!   against central differences.
//! - The lateral-acceleration and steering-rate rows of the dynamic bicycle: a solved MPC step
//!   with the lateral limit active satisfies the KKT conditions.
//! - Closed loop: the same `World` (the same three callables) drives the paper's car, the
//!   sedan (dry, wet) and the truck through the double lane change and the obstacle
//!   scenario; all stay in the corridor and clear of the obstacle, the planned and the
//!   plant's lateral acceleration stay within each vehicle's limit (which binds for the wet
//!   road and the truck) and the steering rate within the vehicle's.
//! - Model mismatch: a kinematic planner on the dynamic sedan predicts (and tracks) worse
//!   than the planner that knows the dynamics, at 10 and 15 m/s.
#![allow(clippy::needless_range_loop)]

use corridor::api::{CorridorSample, State};
use corridor::backends::Backend;
use corridor::experiments::vehicles::{dlc_at, run_mismatch, run_vehicle, VehicleRun};
use corridor::experiments::RunSetup;
use corridor::models::{rk4_step, DynamicBicycle, VehicleConfig, VehicleModel};
use corridor::mpc::ad::{Dual, Dual2};
use corridor::mpc::{MpcTranscription, ProblemData, SpeedTerm, PAPER_DT};
use corridor::nlp::{kkt, Nlp, NlpSolver};
use corridor::planner::Formulation;
use corridor::sim::Scenario;

/// xorshift64*: deterministic test points.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        lo + (hi - lo) * ((r >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn mixed_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / 1f64.max(a.abs()).max(b.abs())
}

const TOL: f64 = 1e-6;

/// Fourth-order central difference of the vector function `f` along coordinate `i`
/// (as `crates/corridor-nlp/tests/common`, with a step of 1e-4 instead of 1e-3 relative:
/// the directional speed term's `sqrt(e² + 0.1²)` bends on a 0.1 m/s scale, so near
/// `v = v_des` a 1e-2 m/s step leaves a truncation error of 3e-5; round-off stays ~1e-10 at
/// the unit weights used here).
fn fd_column(x: &[f64], i: usize, m: usize, mut f: impl FnMut(&[f64], &mut [f64])) -> Vec<f64> {
    let h = 1e-4 * x[i].abs().max(1.0);
    let mut xp = x.to_vec();
    let mut vals = [vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]];
    for (slot, step) in [2.0, 1.0, -1.0, -2.0].iter().enumerate() {
        xp[i] = x[i] + step * h;
        f(&xp, &mut vals[slot]);
    }
    (0..m)
        .map(|r| (8.0 * (vals[1][r] - vals[2][r]) - (vals[0][r] - vals[3][r])) / (12.0 * h))
        .collect()
}

fn sedan() -> DynamicBicycle {
    DynamicBicycle::from_config(&VehicleConfig::preset("sedan").unwrap()).unwrap()
}

fn step_f64(car: &DynamicBicycle, s: &[f64]) -> [f64; 6] {
    rk4_step(
        car,
        &[s[0], s[1], s[2], s[3], s[4], s[5]],
        &[s[6], s[7]],
        PAPER_DT,
    )
}

fn step_gradient(car: &DynamicBicycle, s: &[f64], out: usize) -> [f64; 8] {
    let d: [Dual<8>; 8] = std::array::from_fn(|i| Dual::variable(s[i], i));
    let f = rk4_step(
        car,
        &[d[0], d[1], d[2], d[3], d[4], d[5]],
        &[d[6], d[7]],
        PAPER_DT,
    );
    f[out].eps
}

#[test]
fn dynamic_bicycle_rk4_step_derivatives_match_finite_differences() {
    let car = sedan();
    let mut rng = Rng::new(11);
    for n in 0..30 {
        // Speeds across the blend (0.5..4 m/s kinematic, 4..8 blended, above dynamic).
        let v = if n < 10 {
            rng.uniform(0.5, 4.0)
        } else if n < 20 {
            rng.uniform(4.0, 8.0)
        } else {
            rng.uniform(8.0, 30.0)
        };
        let s = [
            rng.uniform(-50.0, 50.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-3.0, 3.0),
            v,
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-5.0, 2.5),
            rng.uniform(-0.5, 0.5),
        ];
        let d2: [Dual2<8>; 8] = std::array::from_fn(|i| Dual2::variable(s[i], i));
        let f2 = rk4_step(
            &car,
            &[d2[0], d2[1], d2[2], d2[3], d2[4], d2[5]],
            &[d2[6], d2[7]],
            PAPER_DT,
        );
        let f = step_f64(&car, &s);
        for j in 0..8 {
            let col = fd_column(&s, j, 6, |x, out| out.copy_from_slice(&step_f64(&car, x)));
            for i in 0..6 {
                assert_eq!(f2[i].re, f[i], "value of output {i}");
                let g1 = step_gradient(&car, &s, i)[j];
                assert!(
                    mixed_error(g1, col[i]) <= TOL,
                    "v = {v}: dF{i}/ds{j}: {g1} vs {}",
                    col[i]
                );
                assert!(mixed_error(f2[i].grad[j], g1) <= 1e-13, "Dual2 gradient");
            }
        }
        for i in 0..6 {
            for j in 0..8 {
                let hcol = fd_column(&s, j, 8, |x, out| {
                    out.copy_from_slice(&step_gradient(&car, x, i))
                });
                for r in 0..8 {
                    let ad = f2[i].hessian(r, j);
                    assert!(
                        mixed_error(ad, hcol[r]) <= TOL,
                        "v = {v}: d2F{i}/ds{r}ds{j}: {ad} vs {}",
                        hcol[r]
                    );
                }
            }
        }
    }
}

fn dlc_corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    let y = corridor::sim::road::double_lane_change_y(xc);
    let h = 1e-4;
    let dy = (corridor::sim::road::double_lane_change_y(xc + h)
        - corridor::sim::road::double_lane_change_y(xc - h))
        / (2.0 * h);
    CorridorSample::new(xc, y, dy.atan(), 2.5, 2.5)
}

fn dense(
    rows: &[usize],
    cols: &[usize],
    vals: &[f64],
    m: usize,
    n: usize,
    sym: bool,
) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; n]; m];
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
        d[r][c] += v;
        if sym && r != c {
            d[c][r] += v;
        }
    }
    d
}

fn lagrangian_gradient(nlp: &mut dyn Nlp, w: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let n = nlp.num_variables();
    let mut grad = vec![0.0; n];
    nlp.objective_gradient(w, &mut grad).unwrap();
    grad.iter_mut().for_each(|g| *g *= sigma);
    let p = nlp.jacobian_pattern().clone();
    let mut vals = vec![0.0; p.nnz()];
    nlp.jacobian_values(w, &mut vals).unwrap();
    for ((r, c), v) in p.iter().zip(&vals) {
        grad[c] += v * lambda[r];
    }
    grad
}

#[test]
fn the_transcription_of_the_dynamic_bicycle_has_exact_derivatives() {
    let start = State::new(30.0, 1.0, 0.1, 10.0);
    let mut data = ProblemData::on_road(start, &dlc_corridor, 10.0, 8, PAPER_DT, 1.0);
    // The default formulation's path: the speed term through the dynamics' velocity, the
    // first control tied to the previous one, and a keep-out circle (user constraint).
    data.speed_term = SpeedTerm::Directional;
    // Unit speed weight (instead of 1e3): derivatives are linear in the weights, and the
    // fourth-order differences' truncation error (h⁴ f⁽⁵⁾, large for the directional term's
    // sqrt(e² + 0.1²)) would otherwise be scaled by 1e3 too.
    data.weights.speed = 1.0;
    data.previous_control = Some(corridor::api::Control::new(0.3, 0.02));
    for (k, step) in data.steps.iter_mut().enumerate() {
        step.desired_heading = Some(step.corridor.heading + 0.05);
        if k % 2 == 0 {
            step.constraints
                .push(corridor::api::Constraint::keep_out_circle(45.0, 2.0, 1.5));
        }
    }
    // The sedan preset has a lateral-acceleration and a steering-rate limit: their rows
    // (a_lat at both ends of every interval, steering changes) are checked with the others.
    let mut nlp: MpcTranscription<DynamicBicycle, 8> =
        MpcTranscription::new(sedan(), &data).unwrap();
    let layout = nlp.layout().clone();
    assert_eq!(layout.all_lateral_accel_rows().len(), 2 * 8);
    assert_eq!(layout.all_steer_rate_rows().len(), 8);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    assert_eq!(n, 9 * 6 + 8 * 2);
    let mut rng = Rng::new(5);
    for _ in 0..2 {
        let mut w = vec![0.0; n];
        for k in 0..=layout.horizon() {
            let c = if k == 0 {
                (start.x, start.y)
            } else {
                (
                    data.steps[k - 1].corridor.center_x,
                    data.steps[k - 1].corridor.center_y,
                )
            };
            let s = layout.state_index(k);
            w[s] = c.0 + rng.uniform(-1.0, 1.0);
            w[s + 1] = c.1 + rng.uniform(-1.0, 1.0);
            w[s + 2] = rng.uniform(-0.5, 0.5);
            w[s + 3] = rng.uniform(3.0, 15.0);
            w[s + 4] = rng.uniform(-0.5, 0.5);
            w[s + 5] = rng.uniform(-0.3, 0.3);
            if k < layout.horizon() {
                let u = layout.control_index(k);
                w[u] = rng.uniform(-3.0, 2.0);
                w[u + 1] = rng.uniform(-0.4, 0.4);
            }
        }
        // Gradient.
        let mut grad = vec![0.0; n];
        nlp.objective_gradient(&w, &mut grad).unwrap();
        for i in 0..n {
            let col = fd_column(&w, i, 1, |x, out| out[0] = nlp.objective(x).unwrap());
            assert!(
                mixed_error(grad[i], col[0]) <= TOL,
                "gradient {i}: {} vs {}",
                grad[i],
                col[0]
            );
        }
        // Jacobian (dense: entries missing from the pattern fail too).
        let p = nlp.jacobian_pattern().clone();
        let mut vals = vec![0.0; p.nnz()];
        nlp.jacobian_values(&w, &mut vals).unwrap();
        let jac = dense(p.rows(), p.cols(), &vals, m, n, false);
        for i in 0..n {
            let col = fd_column(&w, i, m, |x, out| nlp.constraints(x, out).unwrap());
            for r in 0..m {
                assert!(
                    mixed_error(jac[r][i], col[r]) <= TOL,
                    "J[{r}][{i}]: {} vs {}",
                    jac[r][i],
                    col[r]
                );
            }
        }
        // Hessian of the Lagrangian with random multipliers on every row.
        let sigma = 0.7;
        let lambda: Vec<f64> = (0..m).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let hp = nlp.hessian_pattern().clone();
        let mut hv = vec![0.0; hp.nnz()];
        nlp.hessian_values(&w, sigma, &lambda, &mut hv).unwrap();
        let hess = dense(hp.rows(), hp.cols(), &hv, n, n, true);
        for i in 0..n {
            let col = fd_column(&w, i, n, |x, out| {
                out.copy_from_slice(&lagrangian_gradient(&mut nlp, x, sigma, &lambda))
            });
            for r in 0..n {
                assert!(
                    mixed_error(hess[r][i], col[r]) <= TOL,
                    "H[{r}][{i}]: {} vs {}",
                    hess[r][i],
                    col[r]
                );
            }
        }
    }
}

/// One MPC step of the wet sedan in the double lane change, started in the first bend
/// turning hard (yaw rate 0.25 rad/s at 12 m/s, i.e. `v_x r` = 3 m/s², more than the wet
/// road's 2.45; the full model state as `z_0`): its lateral-acceleration limit binds, and
/// Ipopt's solution satisfies the KKT conditions with those rows active.
#[test]
fn a_solved_step_with_the_lateral_limit_active_satisfies_kkt() {
    let wet = DynamicBicycle::from_config(&VehicleConfig::preset("sedan-wet").unwrap()).unwrap();
    let a_max = wet.limits().lateral_accel_limit().unwrap();
    let road = corridor::sim::Road::double_lane_change(160.0, 2.5, 2.5).unwrap();
    let c = road.at(20.0);
    let start = State::new(c.x, c.y, c.heading, 12.0);
    let mut data = ProblemData::on_road(start, &road, 12.0, 30, PAPER_DT, 1.0);
    data.initial_model_state = Some(vec![c.x, c.y, c.heading, 12.0, 0.05, 0.25]);
    data.previous_control = Some(corridor::api::Control::new(0.0, 0.03));
    let mut nlp: MpcTranscription<DynamicBicycle, 8> = MpcTranscription::new(wet, &data).unwrap();
    let layout = nlp.layout().clone();
    let mut solver =
        corridor::ipopt::IpoptSolver::new(corridor::ipopt::IpoptSettings::default()).unwrap();
    let sol = solver.solve(&mut nlp, None).unwrap();
    assert!(sol.status.is_success(), "{:?}", sol.status);
    let r = kkt::residuals(&mut nlp, &sol).unwrap();
    assert!(r.max() <= 1e-6, "KKT residuals {r:?}");
    // The limit is active: some lateral row sits at ±a_max with a nonzero multiplier.
    let active: Vec<usize> = layout
        .all_lateral_accel_rows()
        .filter(|&row| {
            (sol.g[row].abs() - a_max).abs() < 1e-6 && sol.multipliers.g[row].abs() > 1e-6
        })
        .collect();
    assert!(
        !active.is_empty(),
        "no active lateral row: {:?}",
        &sol.g[layout.all_lateral_accel_rows()]
    );
    // z_0 is the full state given, not the API state with v_y = r = 0.
    let z0 = &sol.x[layout.state_range(0)];
    assert!((z0[4] - 0.05).abs() < 1e-9 && (z0[5] - 0.25).abs() < 1e-9);
    // The first steering angle moved from the previous one by at most rate * dt.
    let rate = wet.limits().steer_rate_limit().unwrap();
    let d0 = sol.x[layout.control_index(0) + 1];
    assert!((d0 - 0.03).abs() <= rate * PAPER_DT + 1e-8, "{d0}");
}

fn run(world: &corridor::sim::World, name: &str) -> VehicleRun {
    let vehicle = VehicleConfig::preset(name).unwrap();
    run_vehicle(
        world,
        &vehicle,
        &RunSetup::reproducible(Formulation::default(), 1.0),
        Backend::Ipopt,
        &mut |_, _| {},
    )
    .unwrap()
}

#[test]
fn the_same_scenarios_drive_every_vehicle_within_its_limits() {
    for scenario in ["double-lane-change", "obstacle"] {
        // Built once: the same three callables for every vehicle.
        let world = Scenario::paper_named(scenario).unwrap().world().unwrap();
        let runs: Vec<VehicleRun> = ["paper-car", "sedan", "sedan-wet", "truck"]
            .iter()
            .map(|v| run(&world, v))
            .collect();
        for r in &runs {
            let m = &r.record.metrics;
            assert!(
                m.max_corridor_violation_m <= 0.01,
                "{scenario}, {}: left the corridor by {}",
                r.vehicle,
                m.max_corridor_violation_m
            );
            assert_eq!(m.fallbacks, 0, "{scenario}, {}", r.vehicle);
            // Every vehicle's body clear of the obstacle's own circle, from one scenario.
            if let Some(c) = m.min_obstacle_clearance_m {
                assert!(c >= -0.01, "{scenario}, {}: clearance {c}", r.vehicle);
            }
            // Reached the end of the road at a usable speed (passed the obstacle).
            assert!(
                m.final_speed_mps > 7.0,
                "{scenario}, {}: final speed {}",
                r.vehicle,
                m.final_speed_mps
            );
        }
        for r in &runs {
            let config = VehicleConfig::preset(match r.vehicle.as_str() {
                v if v.starts_with("paper") => "paper-car",
                v if v.contains("wet") => "sedan-wet",
                v if v.contains("truck") => "truck",
                _ => "sedan",
            })
            .unwrap();
            let (planned, plant) = (
                r.max_planned_lateral_accel_mps2(),
                r.max_plant_lateral_accel_mps2(),
            );
            eprintln!(
                "{scenario}, {}: a_lat planned {planned:.5}, plant {plant:.5}, limit {:?}",
                r.vehicle, r.lateral_accel_limit_mps2
            );
            if let Some(limit) = config.lateral_accel_limit_mps2() {
                // Planned: every applied plan is feasible to the planner's feasibility
                // tolerance (1e-4, in the rows' units, m/s²).
                assert!(
                    planned <= limit + 1e-4,
                    "{scenario}, {}: planned {planned} > {limit}",
                    r.vehicle
                );
                // Plant: the rows hold at both ends of every control interval; between them
                // (the plant model is sampled at its 10 RK4 substeps) the held control's a_lat
                // is not constrained, and the plant's finer integration differs from the
                // planner's one RK4 step by its truncation error. Measured overshoot: at most
                // 5e-4 m/s² (the truck on the double lane change); allowed: 0.5 % of the limit.
                assert!(
                    plant <= limit * 1.005,
                    "{scenario}, {}: plant {plant} > {limit}",
                    r.vehicle
                );
            }
            // Steering rate: every applied control moves from the previous one by at most
            // rate * dt (the default formulation ties u_0 to the applied control).
            if let Some(rate) = config.limits.steer_rate_limit() {
                let steer: Vec<f64> = r.record.steps.iter().map(|s| s.control.steer).collect();
                let worst = steer
                    .windows(2)
                    .map(|w| (w[1] - w[0]).abs())
                    .fold(0.0, f64::max);
                assert!(
                    worst <= rate * PAPER_DT + 1e-6,
                    "{scenario}, {}: steering step {worst} > {}",
                    r.vehicle,
                    rate * PAPER_DT
                );
            }
        }
        if scenario == "double-lane-change" {
            let (paper, dry, wet, truck) = (&runs[0], &runs[1], &runs[2], &runs[3]);
            // Nobody has to slow down: the constraint shapes the line, not the speed.
            assert!(paper.min_speed_mps() > 9.9 && dry.min_speed_mps() > 9.9);
            // The dry sedan's limit (4 m/s²) does not bind; the wet road's (2.45) and the
            // truck's (2.0) do: their plans corner measurably more gently than the dry one's.
            let dry_peak = dry.max_planned_lateral_accel_mps2();
            assert!(dry_peak < 4.0 - 0.5, "dry {dry_peak}");
            assert!(wet.max_planned_lateral_accel_mps2() < dry_peak - 0.5);
            assert!(
                truck.max_planned_lateral_accel_mps2() < wet.max_planned_lateral_accel_mps2() - 0.3
            );
            // The truck spreads its lower lateral acceleration over a wider line.
            assert!(
                truck.record.metrics.max_lateral_error_m
                    > 3.0 * dry.record.metrics.max_lateral_error_m,
                "truck {} vs dry {}",
                truck.record.metrics.max_lateral_error_m,
                dry.record.metrics.max_lateral_error_m
            );
        }
    }
}

#[test]
fn a_kinematic_planner_on_the_dynamic_plant_predicts_and_tracks_worse() {
    let sedan = VehicleConfig::preset("sedan").unwrap();
    for speed in [10.0, 15.0] {
        let world = dlc_at(speed);
        let matched = run_vehicle(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            Backend::Ipopt,
            &mut |_, _| {},
        )
        .unwrap();
        let mismatch = run_mismatch(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            Backend::Ipopt,
            &mut |_, _| {},
        )
        .unwrap();
        for r in [&matched, &mismatch] {
            assert!(
                r.record.metrics.max_corridor_violation_m <= 0.01,
                "{speed} m/s: {}",
                r.planner_model
            );
        }
        assert!(
            mismatch.rms_prediction_error_m() > 10.0 * matched.rms_prediction_error_m(),
            "{speed} m/s: prediction {} vs {}",
            mismatch.rms_prediction_error_m(),
            matched.rms_prediction_error_m()
        );
        assert!(
            mismatch.record.metrics.rms_lateral_error_m
                > 1.5 * matched.record.metrics.rms_lateral_error_m,
            "{speed} m/s: tracking {} vs {}",
            mismatch.record.metrics.rms_lateral_error_m,
            matched.record.metrics.rms_lateral_error_m
        );
    }
}
