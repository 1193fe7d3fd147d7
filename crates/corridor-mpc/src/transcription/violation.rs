//! Diagnostics of a point: the largest constraint or bound violation, and the corridor excess.

use super::MpcTranscription;
use crate::layout::RowKind;
use crate::{EvalError, Nlp};
use corridor_models::VehicleModel;

/// Where the largest violation of a point was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViolationAt {
    /// A constraint row.
    Row(RowKind),
    /// A variable bound (index in `w`).
    Variable(usize),
}

/// The largest violation of the constraints and variable bounds at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// `max(0, g_L - g, g - g_U, x_L - x, x - x_U)` over all rows and variables, in the
    /// row's or variable's units.
    pub max: f64,
    /// Where it is (`None` when nothing is violated).
    pub at: Option<ViolationAt>,
}

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// The largest distance outside the corridor of the positions `(x_k, y_k)`,
    /// `k = 1..=N`, of `w`, m, with the step where it occurs (`None` when every position is
    /// inside). With a soft corridor this is what the slacks allowed; with a hard one it is
    /// the corridor part of [`MpcTranscription::max_violation`].
    ///
    /// # Errors
    /// [`EvalError`] if `w` has the wrong length.
    pub fn corridor_excess(&self, w: &[f64]) -> Result<(f64, Option<usize>), EvalError> {
        self.check_len("corridor excess", w)?;
        let mut out = (0.0, None);
        for k in 1..=self.layout.horizon() {
            let e = self.step_excess(w, k);
            if e > out.0 || e.is_nan() {
                out = (e, Some(k));
            }
        }
        Ok(out)
    }

    /// The largest violation of the constraint and variable bounds at `w`, and where.
    ///
    /// # Errors
    /// [`EvalError`] if the constraints cannot be evaluated at `w`.
    pub fn max_violation(&mut self, w: &[f64]) -> Result<Violation, EvalError> {
        let mut g = std::mem::take(&mut self.scratch.g);
        let result = self.constraints(w, &mut g);
        let mut out = Violation { max: 0.0, at: None };
        if result.is_ok() {
            let (mut lo, mut up) = (
                std::mem::take(&mut self.scratch.lower),
                std::mem::take(&mut self.scratch.upper),
            );
            self.constraint_bounds(&mut lo, &mut up);
            for (row, ((&g, &l), &u)) in g.iter().zip(&lo).zip(&up).enumerate() {
                let v = (l - g).max(g - u);
                if v > out.max {
                    out.max = v;
                    out.at = self.layout.row_kind(row).map(ViolationAt::Row);
                }
            }
            for (i, ((&x, &l), &u)) in w.iter().zip(&self.x_lower).zip(&self.x_upper).enumerate() {
                let v = (l - x).max(x - u);
                if v > out.max {
                    out.max = v;
                    out.at = Some(ViolationAt::Variable(i));
                }
            }
            self.scratch.lower = lo;
            self.scratch.upper = up;
        }
        self.scratch.g = g;
        result.map(|()| out)
    }
}
