//! Shared test fixtures of the transcription: a problem with every kind of row and a
//! dynamic bicycle.

use crate::data::{CorridorConstraint, ProblemData, SpeedTerm};
use corridor_api::{Constraint, CorridorSample, Expr, State};
use corridor_models::{DynamicBicycle, DynamicParams, Geometry, Limits};

/// A small deterministic generator (a linear congruential one).
pub(super) struct Rng(pub(super) u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub(super) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// The paper's limits with a lateral-acceleration and a steering-rate limit.
pub(super) fn limits() -> Limits {
    Limits {
        lateral_accel_max_mps2: Some(3.0),
        steer_rate_max_radps: Some(0.5),
        ..Limits::PAPER
    }
}

/// A winding road along x.
fn corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    CorridorSample::new(xc, 2.0 * (0.1 * xc).sin(), 0.2 * (0.1 * xc).cos(), 2.5, 2.0)
}

/// A problem on [`corridor`] with user constraints on every step.
pub(super) fn data(speed_term: SpeedTerm, soft: bool, horizon: usize) -> ProblemData {
    let mut data = ProblemData::on_road(
        State::new(1.0, 0.3, 0.1, 9.0),
        &corridor,
        10.0,
        horizon,
        0.075,
        1.0,
    );
    data.speed_term = speed_term;
    if soft {
        data.corridor = CorridorConstraint::Soft { penalty: 40.0 };
    }
    data.previous_control = Some(corridor_api::Control::new(0.3, -0.02));
    data.directional_margin_mps = 0.5;
    data.directional_deficit_weight = 1.5;
    for (i, step) in data.steps.iter_mut().enumerate() {
        step.curvature = [0.03, -0.05, 0.0, 0.08, -0.02][i % 5];
        if i % 2 == 0 {
            step.constraints
                .push(Constraint::keep_out_circle(15.0, 1.0, 1.5));
        }
        step.constraints.push(Constraint::custom(
            Expr::y().atan2(Expr::x() + 50.0) * Expr::v() - Expr::psi().sin() * Expr::x(),
        ));
    }
    data
}

/// A dynamic bicycle with [`limits`].
pub(super) fn dynamic() -> DynamicBicycle {
    DynamicBicycle::new(
        Geometry {
            l_f_m: 1.2,
            l_r_m: 1.6,
        },
        DynamicParams {
            mass_kg: 1500.0,
            yaw_inertia_kgm2: 2500.0,
            cornering_stiffness_front_n_per_rad: 80_000.0,
            cornering_stiffness_rear_n_per_rad: 90_000.0,
        },
        limits(),
    )
    .unwrap()
}
