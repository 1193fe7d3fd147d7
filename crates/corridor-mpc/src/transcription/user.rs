//! The user constraints (from `constraint_generator`): compiled to postfix programs once per
//! problem, with their dependency traces.

use super::MpcTranscription;
use crate::ad::Trace;
use crate::data::{DataError, ProblemData};
use crate::layout::Layout;
use corridor_api::{evaluate_postfix_with, postfix_stack_depth};
use corridor_api::{ApiError, ExprError, PostfixOp};
use corridor_models::VehicleModel;
use std::ops::Range;

/// The compiled user constraints of all steps, in row order.
#[derive(Clone, Debug, Default)]
pub(super) struct UserSet<const NS: usize> {
    /// The postfix instructions of every constraint, concatenated.
    pub(super) ops: Vec<PostfixOp>,
    /// Per constraint (user row): its instructions' range in `ops`.
    pub(super) programs: Vec<Range<usize>>,
    /// Per constraint: its dependency trace over the step's model state.
    pub(super) traces: Vec<Trace<NS>>,
    /// Per step `k = 1..=N`: its number of constraints.
    pub(super) counts: Vec<usize>,
    /// The deepest evaluation stack any constraint needs.
    pub(super) max_stack: usize,
}

impl<const NS: usize> UserSet<NS> {
    pub(super) fn clear(&mut self) {
        self.ops.clear();
        self.programs.clear();
        self.traces.clear();
        self.counts.clear();
        self.max_stack = 0;
    }

    pub(super) fn same_structure(&self, other: &Self) -> bool {
        self.counts == other.counts && self.traces == other.traces
    }
}

impl<M: VehicleModel, const NS: usize> MpcTranscription<M, NS> {
    /// The indices (into `programs` and `traces`) of step `k`'s user constraints.
    pub(super) fn user_programs(&self, k: usize) -> Range<usize> {
        let rows = self.layout.user_rows(k);
        let first = self.layout.all_user_rows().start;
        rows.start - first..rows.end - first
    }
}

/// Compiles the user constraints of every step and checks that each evaluates to a finite
/// number at the guess's state for its step.
pub(super) fn compile_user<M: VehicleModel, const NS: usize>(
    model: &M,
    layout: &Layout,
    data: &ProblemData,
    guess: &[f64],
    out: &mut UserSet<NS>,
) -> Result<(), DataError> {
    out.clear();
    let mut stack = Vec::new();
    let mut trace_stack = Vec::new();
    let z_trace = M::vector(Trace::<NS>::variable);
    let p_trace = model.api_array(&z_trace);
    for (i, step) in data.steps.iter().enumerate() {
        let k = i + 1;
        let s = layout.state_index(k);
        let z = M::vector(|j| guess[s + j]);
        let p = model.api_array(&z);
        for (index, c) in step.constraints.iter().enumerate() {
            let start = out.ops.len();
            c.g()
                .postfix_into(&mut out.ops)
                .map_err(|source| ApiError::Constraint { k, index, source })?;
            let ops = &out.ops[start..];
            let value = evaluate_postfix_with(ops, &p, &mut stack).unwrap_or(f64::NAN);
            if !value.is_finite() {
                return Err(ApiError::Constraint {
                    k,
                    index,
                    source: ExprError::NonFiniteValue {
                        value,
                        x: p[0],
                        y: p[1],
                        psi: p[2],
                        v: p[3],
                    },
                }
                .into());
            }
            let trace = evaluate_postfix_with(ops, &p_trace, &mut trace_stack)
                .unwrap_or_else(Trace::constant);
            out.max_stack = out.max_stack.max(postfix_stack_depth(ops));
            out.programs.push(start..out.ops.len());
            out.traces.push(trace);
        }
        out.counts.push(step.constraints.len());
    }
    Ok(())
}
