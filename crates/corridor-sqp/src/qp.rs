//! The QP subproblem of one SQP iteration, solved by the banded interior point
//! ([`crate::banded`]) when its structure allows and it is enabled, else (or when it does not
//! finish) by Clarabel.
//!
//! ```text
//! minimise 1/2 d^T B d + q^T d   subject to  g_L <= g + J d <= g_U,  x_L <= x + d <= x_U
//! ```
//!
//! In Clarabel's form `A d + s = b`, `s` in a cone: equality rows in the zero cone, then the
//! finite upper constraint bounds (`J d + s = g_U - g`), the finite lower ones
//! (`-J d + s = g - g_L`), the finite upper variable bounds, the finite lower ones, all in the
//! nonnegative cone. The sparsity of `A` and of `B` (upper triangle) is fixed by the problem's
//! patterns and bounds, so both solvers are set up once and then only updated. The banded
//! solver takes exactly the same `P`, `A`, `q`, `b` and cone split (equality rows first).

use crate::banded::{BandedQp, BandedQpSettings, BandedQpStatus};
use crate::envelope::Envelope;
use crate::settings::{QpSolver, SqpSettings};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use corridor_nlp::SparsityPattern;
use std::time::Instant;

/// How a QP solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum QpOutcome {
    /// Solved (to full or Clarabel's reduced accuracy).
    Solved,
    /// Clarabel found a certificate of primal infeasibility.
    Infeasible,
    /// Anything else (numerical trouble, QP iteration or time limit).
    Failed,
}

/// Column-compressed structure of `entries` (unique `(row, col)`), and where each entry went.
fn csc_structure(ncols: usize, entries: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_unstable_by_key(|&e| (entries[e].1, entries[e].0));
    let mut colptr = vec![0usize; ncols + 1];
    let mut rowval = Vec::with_capacity(entries.len());
    let mut position = vec![0usize; entries.len()];
    for (pos, &e) in order.iter().enumerate() {
        let (r, c) = entries[e];
        colptr[c + 1] += 1;
        rowval.push(r);
        position[e] = pos;
    }
    for c in 0..ncols {
        colptr[c + 1] += colptr[c];
    }
    (colptr, rowval, position)
}

/// The fixed structure and the value buffers of the QP of one problem shape.
pub(crate) struct Qp {
    n: usize,
    /// NLP rows in the zero cone, the upper and the lower nonnegative blocks.
    pub(crate) eq_rows: Vec<usize>,
    pub(crate) up_rows: Vec<usize>,
    pub(crate) lo_rows: Vec<usize>,
    /// Variables with a finite upper / lower bound.
    pub(crate) xup: Vec<usize>,
    pub(crate) xlo: Vec<usize>,
    /// `(jacobian entry, position in A, sign)`.
    jac_to_a: Vec<(usize, usize, f64)>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    a_val: Vec<f64>,
    /// Position in `P` of each Hessian entry, and of each diagonal entry.
    hess_to_p: Vec<usize>,
    diag_p: Vec<usize>,
    /// Hessian entries on the diagonal.
    hess_diag: Vec<usize>,
    /// `(position in P, jacobian entry a, jacobian entry b)`: `P += rho J_a J_b`.
    jtj: Vec<(usize, usize, usize)>,
    /// Jacobian entries of the equality rows: `(entry, row, col)`.
    eq_entries: Vec<(usize, usize, usize)>,
    p_colptr: Vec<usize>,
    p_rowval: Vec<usize>,
    /// `P` values (upper triangle) of the current QP.
    pub(crate) p_val: Vec<f64>,
    /// Envelope position of each `P` entry (for the definiteness test).
    p_to_env: Vec<usize>,
    env: Envelope,
    /// `q` and `b` of the current QP.
    pub(crate) q: Vec<f64>,
    pub(crate) b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
    settings: DefaultSettings<f64>,
    /// The banded interior-point solver, when the structure is banded and it is enabled.
    banded: Option<BandedQp>,
    /// Which solver answered the last solve: `true` for the banded one.
    pub(crate) last_banded: bool,
    /// Whether the last solve was answered by the banded solver's active-set guess.
    pub(crate) last_guess: bool,
    /// Work buffers of the banded solver's warm start (zero step, multipliers by QP row).
    start_d: Vec<f64>,
    start_y: Vec<f64>,
    /// Work buffer of `diagonal_scales`.
    col_scale: Vec<f64>,
    /// The step `d` and the multipliers of the last solve, in the NLP's convention.
    pub(crate) d: Vec<f64>,
    pub(crate) lambda: Vec<f64>,
    pub(crate) z_lower: Vec<f64>,
    pub(crate) z_upper: Vec<f64>,
    /// Clarabel iterations of the last solve.
    pub(crate) iterations: u32,
}

/// Which problem shape a [`Qp`] was built for (compared to decide whether to rebuild it).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Shape {
    pub(crate) jacobian: SparsityPattern,
    pub(crate) hessian: SparsityPattern,
    /// Finiteness of `(g_L, g_U)` per row and `(x_L, x_U)` per variable, and equality rows.
    pub(crate) bounds: Vec<(bool, bool, bool)>,
}

impl Shape {
    pub(crate) fn new(
        jacobian: &SparsityPattern,
        hessian: &SparsityPattern,
        gl: &[f64],
        gu: &[f64],
        xl: &[f64],
        xu: &[f64],
    ) -> Self {
        let rows = gl
            .iter()
            .zip(gu)
            .map(|(l, u)| (l.is_finite(), u.is_finite(), l == u));
        let vars = xl
            .iter()
            .zip(xu)
            .map(|(l, u)| (l.is_finite(), u.is_finite(), false));
        Self {
            jacobian: jacobian.clone(),
            hessian: hessian.clone(),
            bounds: rows.chain(vars).collect(),
        }
    }

    /// Whether `self` matches the given problem without cloning anything.
    pub(crate) fn matches(
        &self,
        jacobian: &SparsityPattern,
        hessian: &SparsityPattern,
        gl: &[f64],
        gu: &[f64],
        xl: &[f64],
        xu: &[f64],
    ) -> bool {
        if &self.jacobian != jacobian
            || &self.hessian != hessian
            || self.bounds.len() != gl.len() + xl.len()
        {
            return false;
        }
        let rows = gl
            .iter()
            .zip(gu)
            .map(|(l, u)| (l.is_finite(), u.is_finite(), l == u));
        let vars = xl
            .iter()
            .zip(xu)
            .map(|(l, u)| (l.is_finite(), u.is_finite(), false));
        rows.chain(vars).eq(self.bounds.iter().copied())
    }
}

impl Qp {
    /// The QP structure for the problem of `shape` (`n` variables, `m` rows).
    pub(crate) fn new(shape: &Shape, n: usize, m: usize, sqp: &SqpSettings) -> Self {
        let (tolerance, max_iter, equilibrate) = (
            sqp.qp_tolerance,
            sqp.qp_max_iterations,
            sqp.qp_equilibration,
        );
        let banded = sqp.qp_solver == QpSolver::Banded;
        let (mut eq_rows, mut up_rows, mut lo_rows) = (Vec::new(), Vec::new(), Vec::new());
        let mut row_kind = vec![(usize::MAX, usize::MAX); m]; // (up or eq qp row, lo qp row)
        for (j, &(lf, uf, eq)) in shape.bounds[..m].iter().enumerate() {
            if eq && lf {
                eq_rows.push(j);
            } else {
                if uf {
                    up_rows.push(j);
                }
                if lf {
                    lo_rows.push(j);
                }
            }
        }
        let (mut xup, mut xlo) = (Vec::new(), Vec::new());
        for (i, &(lf, uf, _)) in shape.bounds[m..].iter().enumerate() {
            if uf {
                xup.push(i);
            }
            if lf {
                xlo.push(i);
            }
        }
        let (ne, nu, nl) = (eq_rows.len(), up_rows.len(), lo_rows.len());
        for (k, &j) in eq_rows.iter().enumerate() {
            row_kind[j].0 = k;
        }
        for (k, &j) in up_rows.iter().enumerate() {
            row_kind[j].0 = ne + k;
        }
        for (k, &j) in lo_rows.iter().enumerate() {
            row_kind[j].1 = ne + nu + k;
        }
        let m_qp = ne + nu + nl + xup.len() + xlo.len();

        // A: Jacobian rows (with signs), then the bound rows.
        let mut a_entries = Vec::new();
        let mut a_src: Vec<(usize, f64)> = Vec::new(); // (jacobian entry or MAX, value sign)
        for (e, (r, c)) in shape.jacobian.iter().enumerate() {
            let (up, lo) = row_kind[r];
            if up != usize::MAX {
                a_entries.push((up, c));
                a_src.push((e, 1.0));
            }
            if lo != usize::MAX {
                a_entries.push((lo, c));
                a_src.push((e, -1.0));
            }
        }
        let base = ne + nu + nl;
        for (k, &i) in xup.iter().enumerate() {
            a_entries.push((base + k, i));
            a_src.push((usize::MAX, 1.0));
        }
        for (k, &i) in xlo.iter().enumerate() {
            a_entries.push((base + xup.len() + k, i));
            a_src.push((usize::MAX, -1.0));
        }
        let (a_colptr, a_rowval, a_pos) = csc_structure(n, &a_entries);
        let mut a_val = vec![0.0; a_entries.len()];
        let mut jac_to_a = Vec::new();
        for (k, &(e, sign)) in a_src.iter().enumerate() {
            if e == usize::MAX {
                a_val[a_pos[k]] = sign;
            } else {
                jac_to_a.push((e, a_pos[k], sign));
            }
        }

        // P (upper triangle): Hessian, diagonal, and J_E^T J_E.
        let mut p_index = std::collections::HashMap::new();
        let mut p_entries: Vec<(usize, usize)> = Vec::new();
        let mut slot = |r: usize, c: usize, p_entries: &mut Vec<(usize, usize)>| -> usize {
            let key = (r.min(c), r.max(c));
            *p_index.entry(key).or_insert_with(|| {
                p_entries.push(key);
                p_entries.len() - 1
            })
        };
        let hess_slot: Vec<usize> = shape
            .hessian
            .iter()
            .map(|(r, c)| slot(r, c, &mut p_entries))
            .collect();
        let diag_slot: Vec<usize> = (0..n).map(|i| slot(i, i, &mut p_entries)).collect();
        let mut by_row: Vec<Vec<(usize, usize)>> = vec![Vec::new(); m];
        let mut eq_entries = Vec::new();
        for (e, (r, c)) in shape.jacobian.iter().enumerate() {
            if shape.bounds[r].2 && shape.bounds[r].0 {
                by_row[r].push((e, c));
                eq_entries.push((e, r, c));
            }
        }
        let mut jtj_slot = Vec::new();
        for row in &by_row {
            for (a, &(ea, ca)) in row.iter().enumerate() {
                for &(eb, cb) in &row[a..] {
                    jtj_slot.push((slot(ca, cb, &mut p_entries), ea, eb));
                }
            }
        }
        let (p_colptr, p_rowval, p_pos) = csc_structure(n, &p_entries);
        let hess_to_p = hess_slot.iter().map(|&s| p_pos[s]).collect();
        let diag_p = diag_slot.iter().map(|&s| p_pos[s]).collect();
        let jtj = jtj_slot.iter().map(|&(s, a, b)| (p_pos[s], a, b)).collect();
        // Envelope of the lower triangle (transpose of P's upper entries).
        let env = Envelope::new(n, p_entries.iter().map(|&(r, c)| (c, r)));
        let mut p_to_env = vec![0; p_entries.len()];
        for (s, &(r, c)) in p_entries.iter().enumerate() {
            p_to_env[p_pos[s]] = env.index(c, r);
        }

        let mut cones = Vec::new();
        if ne > 0 {
            cones.push(SupportedConeT::ZeroConeT(ne));
        }
        if m_qp > ne {
            cones.push(SupportedConeT::NonnegativeConeT(m_qp - ne));
        }
        let banded = if banded {
            let settings = BandedQpSettings {
                tolerance,
                max_iterations: max_iter,
                active_set_guess: sqp.qp_active_set_guess,
                ..BandedQpSettings::default()
            };
            BandedQp::new(
                n, m_qp, ne, &p_colptr, &p_rowval, &a_colptr, &a_rowval, settings,
            )
            .ok()
        } else {
            None
        };
        Self {
            n,
            eq_rows,
            up_rows,
            lo_rows,
            xup,
            xlo,
            jac_to_a,
            a_colptr,
            a_rowval,
            a_val,
            hess_to_p,
            hess_diag: shape
                .hessian
                .iter()
                .enumerate()
                .filter(|(_, (r, c))| r == c)
                .map(|(e, _)| e)
                .collect(),
            diag_p,
            jtj,
            eq_entries,
            p_colptr,
            p_rowval,
            p_val: vec![0.0; p_entries.len()],
            p_to_env,
            env,
            q: vec![0.0; n],
            b: vec![0.0; m_qp],
            cones,
            solver: None,
            settings: qp_settings(tolerance, max_iter, equilibrate, None),
            banded,
            last_banded: false,
            last_guess: false,
            start_d: vec![0.0; n],
            start_y: vec![0.0; m_qp],
            col_scale: vec![0.0; n],
            d: vec![0.0; n],
            lambda: vec![0.0; m],
            z_lower: vec![0.0; n],
            z_upper: vec![0.0; n],
            iterations: 0,
        }
    }

    /// Writes `A` from the Jacobian values.
    pub(crate) fn set_jacobian(&mut self, jac: &[f64]) {
        for &(e, pos, sign) in &self.jac_to_a {
            self.a_val[pos] = sign * jac[e];
        }
    }

    /// Writes `B = H + rho J_E^T J_E + delta I` into `P`.
    pub(crate) fn set_hessian(&mut self, hess: &[f64], jac: &[f64], rho: f64, delta: f64) {
        self.p_val.fill(0.0);
        for (&pos, &h) in self.hess_to_p.iter().zip(hess) {
            self.p_val[pos] += h;
        }
        if rho != 0.0 {
            for &(pos, a, b) in &self.jtj {
                self.p_val[pos] += rho * jac[a] * jac[b];
            }
        }
        for &pos in &self.diag_p {
            self.p_val[pos] += delta;
        }
    }

    /// Whether the current `P` is positive definite with pivots above `threshold`.
    pub(crate) fn is_positive_definite(&mut self, threshold: f64) -> bool {
        self.env.clear();
        for (&idx, &v) in self.p_to_env.iter().zip(&self.p_val) {
            self.env.add(idx, v);
        }
        self.env.cholesky(threshold)
    }

    /// Largest `|H_ii|` and largest `(J_E^T J_E)_ii` (for scaling the regularisation).
    pub(crate) fn diagonal_scales(&mut self, hess: &[f64], jac: &[f64]) -> (f64, f64) {
        let h = self
            .hess_diag
            .iter()
            .fold(0.0f64, |acc, &e| acc.max(hess[e].abs()));
        let col = &mut self.col_scale;
        col.fill(0.0);
        for &(e, _, c) in &self.eq_entries {
            col[c] += jac[e] * jac[e];
        }
        (h, col.iter().fold(0.0f64, |acc, &v| acc.max(v)))
    }

    /// Writes `q = grad f + rho J_E^T c_E` (with `c_E = g - g_L` on the equality rows) and `b`
    /// from the constraint values `g` (or any linearisation offset in their place) and `x`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn set_vectors(
        &mut self,
        grad: &[f64],
        jac: &[f64],
        rho: f64,
        g: &[f64],
        gl: &[f64],
        gu: &[f64],
        x: &[f64],
        xl: &[f64],
        xu: &[f64],
    ) {
        self.q.copy_from_slice(grad);
        if rho != 0.0 {
            for &(e, r, c) in &self.eq_entries {
                self.q[c] += rho * jac[e] * (g[r] - gl[r]);
            }
        }
        let rows = qp_rows(
            &self.eq_rows,
            &self.up_rows,
            &self.lo_rows,
            &self.xup,
            &self.xlo,
        );
        for (b, row) in self.b.iter_mut().zip(rows) {
            *b = match row {
                QpRow::Equality(j) => gl[j] - g[j],
                QpRow::Upper(j) => gu[j] - g[j],
                QpRow::Lower(j) => g[j] - gl[j],
                QpRow::VariableUpper(i) => xu[i] - x[i],
                QpRow::VariableLower(i) => x[i] - xl[i],
            };
        }
    }

    /// Starts the next banded solve from the step `d = 0` and the NLP multipliers
    /// (`lambda`, `z_L`, `z_U`, mapped to the QP rows; inequality ones raised to `floor`).
    pub(crate) fn warm_start(
        &mut self,
        lambda: &[f64],
        z_lower: &[f64],
        z_upper: &[f64],
        floor: f64,
    ) {
        let Some(bq) = self.banded.as_mut() else {
            return;
        };
        let rows = qp_rows(
            &self.eq_rows,
            &self.up_rows,
            &self.lo_rows,
            &self.xup,
            &self.xlo,
        );
        for (y, row) in self.start_y.iter_mut().zip(rows) {
            *y = match row {
                QpRow::Equality(j) => lambda[j],
                QpRow::Upper(j) => lambda[j].max(0.0),
                QpRow::Lower(j) => (-lambda[j]).max(0.0),
                QpRow::VariableUpper(i) => z_upper[i],
                QpRow::VariableLower(i) => z_lower[i],
            };
        }
        // Lengths match by construction; a non-finite multiplier just keeps the default start.
        let _ = bq.set_start(&self.start_d, &self.start_y, floor);
    }

    /// Sets the banded solver's tolerance for the following solves (Clarabel, the fallback,
    /// keeps the fixed [`crate::SqpSettings::qp_tolerance`]).
    pub(crate) fn set_tolerance(&mut self, tolerance: f64) {
        if let Some(bq) = self.banded.as_mut() {
            bq.set_tolerance(tolerance);
        }
    }

    /// Solves the QP with the current data, stopping at `deadline` (`None`: no deadline; a
    /// Clarabel QP stopped by it is `Failed`; the banded solver, tens of µs per iteration at
    /// N = 30, is not interrupted); on success `d` and the multipliers are set.
    pub(crate) fn solve(&mut self, deadline: Option<Instant>) -> QpOutcome {
        self.last_banded = false;
        self.last_guess = false;
        self.iterations = 0;
        if let Some(bq) = self.banded.as_mut() {
            let status = bq.solve(&self.p_val, &self.a_val, &self.q, &self.b);
            self.iterations = bq.iterations();
            self.last_guess = bq.guess_accepted();
            match status {
                Ok(BandedQpStatus::Solved | BandedQpStatus::AlmostSolved) => {
                    self.last_banded = true;
                    self.d.copy_from_slice(bq.x());
                    scatter(
                        bq.y(),
                        &self.eq_rows,
                        &self.up_rows,
                        &self.lo_rows,
                        &self.xup,
                        &self.xlo,
                        &mut self.lambda,
                        &mut self.z_lower,
                        &mut self.z_upper,
                    );
                    return QpOutcome::Solved;
                }
                Ok(BandedQpStatus::Infeasible) => {
                    self.last_banded = true;
                    return QpOutcome::Infeasible;
                }
                // Anything else: let Clarabel try the same QP.
                _ => {}
            }
        }
        let banded_iterations = self.iterations;
        let fresh = match self.solver.as_mut() {
            Some(s) => {
                let ok = s.update_P(&self.p_val).is_ok()
                    && s.update_A(&self.a_val).is_ok()
                    && s.update_q(&self.q).is_ok()
                    && s.update_b(&self.b).is_ok();
                !ok
            }
            None => true,
        };
        if fresh {
            let p = CscMatrix::new(
                self.n,
                self.n,
                self.p_colptr.clone(),
                self.p_rowval.clone(),
                self.p_val.clone(),
            );
            let a = CscMatrix::new(
                self.b.len(),
                self.n,
                self.a_colptr.clone(),
                self.a_rowval.clone(),
                self.a_val.clone(),
            );
            match DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, self.settings.clone()) {
                Ok(s) => self.solver = Some(s),
                Err(_) => return QpOutcome::Failed,
            }
        }
        let Some(solver) = self.solver.as_mut() else {
            return QpOutcome::Failed;
        };
        // Checked at every interior-point iteration. (Clarabel's own `time_limit` counts the
        // solver's set-up time too, so on a solver set up once and reused it would stop
        // early.)
        match deadline {
            Some(d) => solver.set_termination_callback(move |_| Instant::now() >= d),
            None => solver.unset_termination_callback(),
        }
        solver.solve();
        let sol = &solver.solution;
        self.iterations = banded_iterations + sol.iterations;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return QpOutcome::Infeasible
            }
            _ => return QpOutcome::Failed,
        }
        if sol.x.iter().chain(&sol.z).any(|v| !v.is_finite()) {
            return QpOutcome::Failed;
        }
        self.d.copy_from_slice(&sol.x);
        scatter(
            &sol.z,
            &self.eq_rows,
            &self.up_rows,
            &self.lo_rows,
            &self.xup,
            &self.xlo,
            &mut self.lambda,
            &mut self.z_lower,
            &mut self.z_upper,
        );
        QpOutcome::Solved
    }

    /// Solves the elastic QP: the constraint rows may be violated at a cost of `penalty` per
    /// unit (equalities through two slacks `p - n`, inequalities through one), the variable
    /// bounds stay hard. Uses the current `P`, `A`, `q`, `b`. On success `d` and the
    /// multipliers are set and the linearised l1 violation `sum of the slacks` is returned.
    pub(crate) fn solve_elastic(&mut self, penalty: f64, time_left: Option<f64>) -> Option<f64> {
        let n = self.n;
        let ne = self.eq_rows.len();
        let nin = self.up_rows.len() + self.lo_rows.len();
        let n_rows_g = ne + nin;
        let ns = 2 * ne + nin;
        let nt = n + ns;
        // A columns: the original A (columns 0..n, all rows), then slack columns.
        let mut colptr = self.a_colptr.clone();
        let mut rowval = self.a_rowval.clone();
        let mut val = self.a_val.clone();
        let m_orig = self.b.len();
        let m_tot = m_orig + ns; // slack sign rows -s <= 0 appended
                                 // Slack columns: for eq row k: p (coef -1) and n (coef +1); for ineq row: -1.
        let mut s = 0;
        let mut push_col = |row: usize, coef: f64, s: usize| {
            rowval.push(row);
            val.push(coef);
            rowval.push(m_orig + s);
            val.push(-1.0);
            colptr.push(rowval.len());
        };
        for k in 0..ne {
            push_col(k, -1.0, s);
            s += 1;
            push_col(k, 1.0, s);
            s += 1;
        }
        for k in ne..n_rows_g {
            push_col(k, -1.0, s);
            s += 1;
        }
        let a = CscMatrix::new(m_tot, nt, colptr, rowval, val);
        let mut pc = self.p_colptr.clone();
        pc.extend(std::iter::repeat_n(self.p_val.len(), ns));
        let p = CscMatrix::new(nt, nt, pc, self.p_rowval.clone(), self.p_val.clone());
        let mut q = self.q.clone();
        q.extend(std::iter::repeat_n(penalty, ns));
        let mut b = self.b.clone();
        b.extend(std::iter::repeat_n(0.0, ns));
        let mut cones = Vec::new();
        if ne > 0 {
            cones.push(SupportedConeT::ZeroConeT(ne));
        }
        cones.push(SupportedConeT::NonnegativeConeT(m_tot - ne));
        // Always equilibrated, whatever `qp_equilibration` says for the ordinary QPs: the
        // elastic QP is needed exactly where the linearisation is bad, and its slack costs
        // (the penalty, 1e5–1e6 behind a binding lead) sit next to O(1) data and a `rho` of
        // up to 1e6–1e8. Unscaled, Clarabel called these QPs dual infeasible after one
        // iteration (campaign run 1:95 with full SQP: 128 of 130 fallback steps
        // `numericalerror`); equilibrated they solve (64 fallback steps, 24 of them
        // `numericalerror`; campaign seed 1: 1040 → 632 fallback steps).
        let settings = qp_settings(
            self.settings.tol_feas,
            self.settings.max_iter,
            true,
            time_left,
        );
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
        solver.solve();
        let sol = &solver.solution;
        self.iterations = sol.iterations;
        if !matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) || sol.x.iter().chain(&sol.z).any(|v| !v.is_finite())
        {
            return None;
        }
        self.d.copy_from_slice(&sol.x[..n]);
        let violation = sol.x[n..].iter().map(|v| v.max(0.0)).sum();
        scatter(
            &sol.z,
            &self.eq_rows,
            &self.up_rows,
            &self.lo_rows,
            &self.xup,
            &self.xlo,
            &mut self.lambda,
            &mut self.z_lower,
            &mut self.z_upper,
        );
        Some(violation)
    }
}

/// Maps the QP multipliers `z` (Clarabel's row order) to the NLP's `lambda`, `z_L`, `z_U`.
#[allow(clippy::too_many_arguments)]
fn scatter(
    z: &[f64],
    eq_rows: &[usize],
    up_rows: &[usize],
    lo_rows: &[usize],
    xup: &[usize],
    xlo: &[usize],
    lambda: &mut [f64],
    z_lower: &mut [f64],
    z_upper: &mut [f64],
) {
    lambda.fill(0.0);
    z_lower.fill(0.0);
    z_upper.fill(0.0);
    for (&zk, row) in z.iter().zip(qp_rows(eq_rows, up_rows, lo_rows, xup, xlo)) {
        match row {
            QpRow::Equality(j) => lambda[j] = zk,
            QpRow::Upper(j) => lambda[j] += zk,
            QpRow::Lower(j) => lambda[j] -= zk,
            QpRow::VariableUpper(i) => z_upper[i] = zk,
            QpRow::VariableLower(i) => z_lower[i] = zk,
        }
    }
}

/// What a row of the QP's stacked constraints is, in their order: the equality rows, the
/// upper then the lower sides of the inequality rows (NLP row index `j`), then the upper and
/// the lower variable bounds (variable index `i`).
#[derive(Clone, Copy)]
enum QpRow {
    Equality(usize),
    Upper(usize),
    Lower(usize),
    VariableUpper(usize),
    VariableLower(usize),
}

/// The QP rows in their stacked order (see [`QpRow`]); the one place that order is written
/// for the vectors (the matrix is assembled in the same order in `Qp::new`).
fn qp_rows<'a>(
    eq_rows: &'a [usize],
    up_rows: &'a [usize],
    lo_rows: &'a [usize],
    xup: &'a [usize],
    xlo: &'a [usize],
) -> impl Iterator<Item = QpRow> + 'a {
    let rows = |list: &'a [usize], kind: fn(usize) -> QpRow| list.iter().map(move |&j| kind(j));
    rows(eq_rows, QpRow::Equality)
        .chain(rows(up_rows, QpRow::Upper))
        .chain(rows(lo_rows, QpRow::Lower))
        .chain(rows(xup, QpRow::VariableUpper))
        .chain(rows(xlo, QpRow::VariableLower))
}

fn qp_settings(
    tolerance: f64,
    max_iter: u32,
    equilibrate: bool,
    time_left: Option<f64>,
) -> DefaultSettings<f64> {
    let mut s = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .equilibrate_enable(equilibrate)
        .input_sparse_dropzeros(false)
        .max_iter(max_iter)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .build()
        .unwrap_or_default();
    s.time_limit = time_left.unwrap_or(f64::INFINITY).max(1e-6);
    s
}
