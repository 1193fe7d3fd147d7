//! The second-order stage of full SQP at a first-order point: the test of
//! [`crate::second_order`] and, where it finds negative curvature, one step along it.
//!
//! The step: `p` from the test (its sign making `grad f^T p <= 0`, scaled to `|p|_inf = 1`),
//! the trial point `x + alpha p` pulled back onto the linearised constraints by a correction
//! QP (`minimise 1/2 s^T B s` subject to the QP's constraints linearised at `x` and offset by
//! `g(x + alpha p)`, so that the equality rows' second-order drift along `p` is removed and
//! the inequality rows stay satisfied), accepted when the l1 merit function decreases by the
//! Armijo fraction of the predicted second-order change, `phi <= phi_0 + armijo alpha^2 / 2
//! p^T H p` (`p^T H p < 0`); `alpha` halves from 1 down to [`MIN_ALPHA`]. At a KKT point the
//! first-order change of the Lagrangian along `p` vanishes and the correction's change of
//! `f` is `lambda^T` times the rows' drift, so the merit change is `alpha^2 / 2 p^T H p`
//! plus higher order: a genuine saddle is left by a short enough step.

use super::{dot, inf_norm, penalty_update, Workspace};
use crate::qp::QpOutcome;
use crate::second_order::{PointData, SecondOrder};
use crate::settings::SqpSettings;
use crate::solver::{count_qp, SolveReport};
use corridor_nlp::{Nlp, SolverError};
use std::time::Instant;

/// The shortest negative-curvature step tried, relative to `|p|_inf = 1` (dimensionless).
const MIN_ALPHA: f64 = 1e-6;

/// What the second-order stage decided.
pub(super) enum Stage {
    /// Stop here with this verdict.
    Stop(SecondOrder),
    /// A negative-curvature step was accepted; the objective at the new point.
    Moved(f64),
}

/// Runs the test at the current first-order point and, if it finds negative curvature,
/// tries the step of the module docs. `mu` is the merit penalty (raised to cover the
/// multipliers).
pub(super) fn second_order_stage(
    w: &mut Workspace,
    nlp: &mut dyn Nlp,
    report: &mut SolveReport,
    settings: &SqpSettings,
    mu: &mut f64,
    f: f64,
    deadline: Option<Instant>,
) -> Result<Stage, SolverError> {
    if w.unshifted {
        // The last QP's convexification factorised `H + rho J_E^T J_E` (or with the
        // estimated active rows added) at the previous iterate and found it positive
        // definite without a shift: the Lagrangian's Hessian there is positive definite on
        // the null space of the equality rows, which contains that of the active set. The
        // point is one converged step (of the size of the KKT error) away, so the test is
        // not repeated: a normal step pays nothing for it.
        return Ok(Stage::Stop(SecondOrder::Verified));
    }
    nlp.hessian_values(&w.x, 1.0, &w.lambda, &mut w.hess)?;
    if w.hess.iter().any(|v| !v.is_finite()) {
        return Ok(Stage::Stop(SecondOrder::NotChecked));
    }
    w.curvature.mark_active(&PointData {
        g: &w.g,
        gl: &w.gl,
        gu: &w.gu,
        lambda: &w.lambda,
        x: &w.x,
        xl: &w.xl,
        xu: &w.xu,
        z_lower: &w.z_lower,
        z_upper: &w.z_upper,
    });
    let verdict = match w
        .curvature
        .run(&w.hess, &w.jac, w.rho, &mut report.second_order_tests)
    {
        Ok(()) => return Ok(Stage::Stop(SecondOrder::Verified)),
        Err(verdict) => verdict,
    };
    // The direction, oriented downhill and scaled.
    w.nc_dir.copy_from_slice(&w.curvature.direction);
    let sign = if dot(&w.grad, &w.nc_dir) > 0.0 {
        -1.0
    } else {
        1.0
    };
    let scale = sign / inf_norm(&w.nc_dir).max(f64::MIN_POSITIVE);
    for v in &mut w.nc_dir {
        *v *= scale;
    }
    let curvature = w.curvature.curvature(&w.hess, &w.nc_dir);
    // (NaN fails too.)
    if curvature.is_nan() || curvature >= 0.0 {
        return Ok(Stage::Stop(verdict));
    }
    // The correction QP's Hessian: the convexified one at this point.
    if w.convexify(&mut report.convexification_tests).is_none() {
        return Ok(Stage::Stop(verdict));
    }
    w.qp.set_jacobian(&w.jac);
    w.qp.set_tolerance(settings.qp_tolerance);
    *mu = penalty_update(*mu, inf_norm(&w.lambda));
    let phi0 = f + *mu * w.violation(&w.g);
    let mut alpha = 1.0;
    while alpha >= MIN_ALPHA {
        let predicted = 0.5 * alpha * alpha * curvature;
        if predicted.abs() <= 10.0 * f64::EPSILON * phi0.abs().max(1.0) {
            break;
        }
        if let Some(ft) = try_step(w, nlp, report, settings, alpha, deadline)? {
            let phi = ft + *mu * w.violation(&w.g_trial);
            if phi.is_finite() && phi <= phi0 + settings.armijo * predicted {
                std::mem::swap(&mut w.x, &mut w.x_trial);
                std::mem::swap(&mut w.g, &mut w.g_trial);
                nlp.objective_gradient(&w.x, &mut w.grad)?;
                nlp.jacobian_values(&w.x, &mut w.jac)?;
                report.negative_curvature_steps += 1;
                return Ok(Stage::Moved(ft));
            }
        }
        alpha *= 0.5;
    }
    Ok(Stage::Stop(verdict))
}

/// `x_trial = x + alpha p + s` with `s` the correction QP's step from `x + alpha p`, and
/// `g_trial` its constraint values; the objective there, or `None` when the correction QP
/// was not solved.
fn try_step(
    w: &mut Workspace,
    nlp: &mut dyn Nlp,
    report: &mut SolveReport,
    settings: &SqpSettings,
    alpha: f64,
    deadline: Option<Instant>,
) -> Result<Option<f64>, SolverError> {
    for (i, s) in w.step.iter_mut().enumerate() {
        *s = alpha * w.nc_dir[i];
    }
    w.trial_point(1.0);
    nlp.constraints(&w.x_trial, &mut w.g_trial)?;
    if w.g_trial.iter().any(|v| !v.is_finite()) {
        return Ok(None);
    }
    // Zero linear term: the smallest correction in B's norm (the active rows' and equality
    // rows' exact terms of the convexification use the trial offsets).
    let grad = if w.augmented {
        w.active.augment_gradient(
            &w.zeros_n,
            &w.jac,
            &w.g_trial,
            w.rho,
            w.shape.jacobian.cols(),
        );
        &w.active.grad_aug
    } else {
        &w.zeros_n
    };
    w.qp.set_vectors(
        grad, &w.jac, w.rho, &w.g_trial, &w.gl, &w.gu, &w.x_trial, &w.xl, &w.xu,
    );
    if let Some(floor) = settings.qp_warm_start {
        w.qp.warm_start(&w.zeros_m, &w.zeros_n, &w.zeros_n, floor);
    }
    let outcome = w.qp.solve(deadline);
    report.qp_iterations += w.qp.iterations;
    count_qp(report, &w.qp);
    if outcome != QpOutcome::Solved {
        return Ok(None);
    }
    // step = (x + alpha p, clipped) - x + s.
    for i in 0..w.x.len() {
        w.step[i] = w.x_trial[i] - w.x[i] + w.qp.d[i];
    }
    w.trial_point(1.0);
    let ft = nlp.objective(&w.x_trial)?;
    nlp.constraints(&w.x_trial, &mut w.g_trial)?;
    Ok(ft.is_finite().then_some(ft))
}
