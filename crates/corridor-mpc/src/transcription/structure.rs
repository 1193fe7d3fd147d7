//! The sparsity patterns of the Jacobian and the Hessian, and the maps from each stage's
//! element derivatives to pattern positions: derived once per problem shape from one
//! evaluation of the stage functions on [`Trace`].

use super::cost::{body_corridor_row, control_cost, state_cost};
use super::user::UserSet;
use super::StepNumbers;
use crate::ad::{Dual, Trace};
use crate::data::SpeedTerm;
use crate::layout::Layout;
use crate::SparsityPattern;
use corridor_api::HalfPlane;
use corridor_models::{rk4_step, VehicleModel, NU};
use std::collections::{BTreeSet, HashMap};

/// One local Hessian entry of an element and where it goes in the values array.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scatter {
    pub(super) i: usize,
    pub(super) j: usize,
    pub(super) idx: usize,
}

/// Patterns and the maps from element derivatives to pattern positions.
#[derive(Clone, Debug)]
pub(super) struct Structure {
    /// Per model state `i`: which stage inputs `F_i` depends on.
    pub(super) dyn_deps: Vec<u64>,
    /// Which model states the corridor rows depend on.
    pub(super) corridor_dep: u64,
    /// Which stage inputs the model's lateral acceleration at the start and at the end of
    /// the interval depend on (0 without the rows).
    pub(super) lateral_dep: [u64; 2],

    /// The stage inputs with dynamics curvature (those in a nonzero Hessian entry of the RK4
    /// step or the lateral acceleration), ascending.
    pub(super) dyn_active: Vec<usize>,
    /// Per stage input: its position in `dyn_active`, or `usize::MAX` (a constant for the
    /// dynamics part's `Dual2`).
    pub(super) dyn_pos: Vec<usize>,
    /// The stage inputs with curvature in the two state-cost parts (accuracy; speed term
    /// through the velocity and corridor rows; see `cost_lagrangian`), ascending; the
    /// user constraints are not included.
    pub(super) cost_active: [Vec<usize>; 2],
    /// Per part and stage input: its position in `cost_active`, or `usize::MAX`.
    pub(super) cost_pos: [Vec<usize>; 2],
    /// The speed part over the lateral offset instead of the position, when the model
    /// allows it (see [`OffsetReduction`]); else it goes over `cost_active[1]`.
    pub(super) offset: Option<OffsetReduction>,
    /// Lower Hessian pattern of the dynamics (union over outputs), local to a stage.
    pub(super) dyn_hess: Vec<(usize, usize)>,
    /// Lower Hessian pattern of the state terms (cost, corridor), local to a stage.
    pub(super) state_hess: Vec<(usize, usize)>,
    /// Lower Hessian pattern of the control element `(u_{k-1}, u_k)`.
    pub(super) ctrl_hess: Vec<(usize, usize)>,
    pub(super) jacobian: SparsityPattern,
    pub(super) jacobian_base_rows: Vec<usize>,
    pub(super) jacobian_base_cols: Vec<usize>,
    pub(super) hessian: SparsityPattern,
    pub(super) hessian_base_rows: Vec<usize>,
    pub(super) hessian_base_cols: Vec<usize>,
    pub(super) hessian_base: HashMap<(usize, usize), usize>,
    /// Scatter lists of the blocks `k = 0..=N` (block `N` is `z_N` alone).
    pub(super) block_scatter: Vec<Scatter>,
    pub(super) block_start: Vec<usize>,
    /// Scatter lists of the control elements `k = 0..N`.
    pub(super) ctrl_scatter: Vec<Scatter>,
    pub(super) ctrl_start: Vec<usize>,
}

/// The speed part of the stage Lagrangian (speed term plus corridor rows) differentiated
/// over the lateral offset `n` ([`lateral_offset`]) and the stage inputs other than the
/// position, instead of over `x` and `y` separately: one input fewer (4 instead of 5 for both
/// bicycles).
///
/// Exact under conditions checked on [`Trace`] at construction: the API position `(p_0,
/// p_1)` is affine in the stage inputs (so `n` is, with the constant gradient
/// `a = J_p^T normal`, and the corridor rows have no curvature at all), and neither the
/// heading, the speed nor the dynamics' velocity depends on the inputs the position does
/// (so the speed term is `J(n(s), q)` with `q` the other inputs). Then, with `H` the
/// Hessian of `J` over `(n, q)`: `d²/ds_i ds_j = a_i a_j H_nn` for position inputs `i, j`,
/// `a_i H_nq` across, and `H_qq` among the others. A model for which the conditions fail
/// keeps the direct path.
#[derive(Clone, Debug)]
pub(super) struct OffsetReduction {
    /// Per stage input `i`: `(dp_0/ds_i, dp_1/ds_i)`, constant.
    pub(super) position_grad: Vec<[f64; 2]>,
    /// The stage inputs the position depends on, ascending.
    pub(super) position_inputs: Vec<usize>,
    /// The other stage inputs with curvature in the speed part, ascending (AD input
    /// `1 + a` for `active[a]`; `n` is AD input 0).
    pub(super) active: Vec<usize>,
    /// Per stage input: its AD input, or `usize::MAX` (a constant).
    pub(super) pos: Vec<usize>,
}

impl OffsetReduction {
    /// The reduction, if the traces (over the stage inputs) of the API state `p`, the
    /// dynamics' velocity `vel` and the speed part `speed_part` (all speed terms and the
    /// corridor rows) satisfy its conditions; `grad` are the Jacobian rows of `(p_0, p_1)` at
    /// any point (constant when they are affine).
    fn new<const NS: usize>(
        p: &[Trace<NS>; 4],
        vel: &[Trace<NS>; 2],
        speed_part: &Trace<NS>,
        grad: [[f64; NS]; 2],
    ) -> Option<Self> {
        let affine = |t: &Trace<NS>| t.hess.iter().all(|&h| h == 0);
        if !(affine(&p[0]) && affine(&p[1])) {
            return None;
        }
        let position = p[0].dep | p[1].dep;
        if position & (p[2].dep | p[3].dep | vel[0].dep | vel[1].dep) != 0 {
            return None;
        }
        let active: Vec<usize> = (0..NS)
            .filter(|&i| position & (1 << i) == 0 && speed_part.hess[i] != 0)
            .collect();
        let mut pos = vec![usize::MAX; NS];
        for (a, &i) in active.iter().enumerate() {
            pos[i] = a + 1;
        }
        Some(Self {
            position_grad: (0..NS).map(|i| [grad[0][i], grad[1][i]]).collect(),
            position_inputs: bits(position).collect(),
            active,
            pos,
        })
    }
}

pub(super) fn bits(mut mask: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        if mask == 0 {
            None
        } else {
            let j = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            Some(j)
        }
    })
}

pub(super) fn lower_pairs<const N: usize>(t: &Trace<N>, limit: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..N.min(limit) {
        for j in 0..=i {
            if t.hessian_has(i, j) {
                out.push((i, j));
            }
        }
    }
    out
}

/// The patterns and scatter maps of a problem of this shape: one evaluation of every stage
/// function on [`Trace`], then the parts of the patterns that do not depend on the user
/// constraints, then those that do.
pub(super) fn build_structure<M: VehicleModel, const NS: usize>(
    model: &M,
    layout: &Layout,
    dt: f64,
    user: &UserSet<NS>,
) -> Structure {
    let mut structure = stage_structure::<M, NS>(model, layout, dt);
    base_jacobian(layout, &mut structure);
    base_hessian(layout, &mut structure);
    rebuild_user_structure(layout, user, &mut structure);
    structure
}

/// Step numbers for the pattern evaluation on [`Trace`]: every coefficient nonzero, so no
/// dependency is lost to a zero.
fn pattern_step() -> StepNumbers {
    StepNumbers {
        center: [0.0; 2],
        heading_cs: [1.0, 0.0],
        normal: [0.0, 1.0],
        curvature: 1.0,
        margin: 1.0,
        deficit_weight: 1.0,
        time_weight: 1.0,
        row_planes: [HalfPlane {
            ax: 1.0,
            ay: 1.0,
            b: 0.0,
        }; 4],
        v_des: 0.0,
    }
}

/// The control element's trace over `(a_{k-1}, delta_{k-1}, a_k, delta_k)`.
fn control_trace() -> Trace<4> {
    let prev = [Trace::<4>::variable(0), Trace::variable(1)];
    let cur = [Trace::<4>::variable(2), Trace::variable(3)];
    let (j, s, a) = control_cost(Some(prev), cur);
    j + s + a
}

/// The stage-local structure (dependencies, curvature inputs, local Hessian patterns) from
/// one evaluation of the stage functions on [`Trace`]; the global patterns are left empty.
fn stage_structure<M: VehicleModel, const NS: usize>(
    model: &M,
    layout: &Layout,
    dt: f64,
) -> Structure {
    let nx = M::NX;
    // Dynamics: one evaluation of the RK4 step on traces.
    let z = M::vector(Trace::<NS>::variable);
    let u = [Trace::variable(nx), Trace::variable(nx + 1)];
    let f = rk4_step(model, &z, &u, dt);
    let dyn_deps: Vec<u64> = f.as_ref().iter().map(|t| t.dep).collect();
    let dyn_union = f
        .as_ref()
        .iter()
        .fold(Trace::<NS>::constant(), |acc, &t| acc + t);
    // State terms: both speed terms (the pattern must not depend on the choice) and the
    // corridor rows.
    let p = model.api_array(&z);
    let st = pattern_step();
    let (acc, paper) = state_cost(&p, None, &st, SpeedTerm::Paper);
    let (_, vv) = state_cost(&p, None, &st, SpeedTerm::VelocityVector);
    let (_, dir) = state_cost(&p, None, &st, SpeedTerm::Directional);
    // With the body's outline the rows also depend on the heading (through its corners).
    let body_point = if layout.corridor_points_per_side() == 2 {
        [1.0, 1.0]
    } else {
        [0.0, 0.0]
    };
    let row = body_corridor_row(&p, &st.row_planes[0], body_point);
    let state_union = acc + paper + vv + dir + row;
    // Stages with a control: the speed terms through the dynamics' velocity couple z_k and u_k.
    let xdot = model.api_array(&model.dynamics(&z, &u));
    let vel = Some([xdot[0], xdot[1]]);
    let (_, vv_u) = state_cost(&p, vel, &st, SpeedTerm::VelocityVector);
    let (_, dir_u) = state_cost(&p, vel, &st, SpeedTerm::Directional);
    // The dynamics part of the stage Lagrangian alone (RK4 step, lateral acceleration):
    // which inputs have curvature there.
    let mut dyn_part = dyn_union;
    let mut dyn_union = dyn_union + vv_u + dir_u;
    // The model's lateral acceleration, a stage function of (z_k, u_k), when it is limited.
    let mut lateral_dep = [0; 2];
    if !layout.lateral_accel_rows(0).is_empty() {
        let start = model.lateral_accel(&z, &u);
        let end = model.lateral_accel(&f, &u);
        lateral_dep = [start.dep, end.dep];
        dyn_union = dyn_union + start + end;
        dyn_part = dyn_part + start + end;
    }
    let (dyn_active, dyn_pos) = active_inputs(&dyn_part);
    let (acc_active, acc_pos) = active_inputs(&acc);
    let speed_part = paper + vv + dir + row + vv_u + dir_u;
    let (rest_active, rest_pos) = active_inputs(&speed_part);
    let pd = model.api_array(&M::vector(|i| Dual::<NS>::variable(0.0, i)));
    let offset = OffsetReduction::new(&p, &[xdot[0], xdot[1]], &speed_part, [pd[0].eps, pd[1].eps]);
    Structure {
        dyn_active,
        dyn_pos,
        cost_active: [acc_active, rest_active],
        cost_pos: [acc_pos, rest_pos],
        offset,
        dyn_deps,
        corridor_dep: row.dep,
        lateral_dep,
        dyn_hess: lower_pairs(&dyn_union, NS),
        state_hess: lower_pairs(&state_union, nx),
        ctrl_hess: lower_pairs(&control_trace(), 4),
        jacobian: SparsityPattern::empty(0, 0),
        jacobian_base_rows: Vec::new(),
        jacobian_base_cols: Vec::new(),
        hessian: SparsityPattern::empty(0, 0),
        hessian_base_rows: Vec::new(),
        hessian_base_cols: Vec::new(),
        hessian_base: HashMap::new(),
        block_scatter: Vec::new(),
        block_start: Vec::new(),
        ctrl_scatter: Vec::new(),
        ctrl_start: Vec::new(),
    }
}

/// The Jacobian entries that do not depend on the user constraints: the initial-state,
/// dynamics and corridor rows, in row order.
fn base_jacobian(layout: &Layout, structure: &mut Structure) {
    let nx = layout.nx();
    let (rows, cols) = (
        &mut structure.jacobian_base_rows,
        &mut structure.jacobian_base_cols,
    );
    for i in 0..nx {
        rows.push(i);
        cols.push(layout.state_index(0) + i);
    }
    for k in 0..layout.horizon() {
        for (i, &dep) in structure.dyn_deps.iter().enumerate() {
            let row = layout.dynamics_rows(k).start + i;
            rows.push(row);
            cols.push(layout.state_index(k + 1) + i);
            for jj in bits(dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
        }
    }
    for k in 1..=layout.horizon() {
        for row in layout.corridor_rows(k) {
            for jj in bits(structure.corridor_dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
            if let Some(slack) = layout.slack_index(k) {
                rows.push(row);
                cols.push(slack);
            }
        }
    }
}

/// The Hessian entries that do not depend on the user constraints (dynamics, state terms,
/// control elements), sorted, with the control elements' scatter maps.
fn base_hessian(layout: &Layout, structure: &mut Structure) {
    let mut base = BTreeSet::new();
    for k in 0..=layout.horizon() {
        let s = layout.state_index(k);
        if k < layout.horizon() {
            for &(i, j) in &structure.dyn_hess {
                base.insert((s + i, s + j));
            }
        }
        if k >= 1 {
            for &(i, j) in &structure.state_hess {
                base.insert((s + i, s + j));
            }
        }
    }
    for k in 0..layout.horizon() {
        for &(i, j) in &structure.ctrl_hess {
            if let (Some(gi), Some(gj)) = (ctrl_global(layout, k, i), ctrl_global(layout, k, j)) {
                base.insert((gi, gj));
            }
        }
    }
    for (idx, &(r, c)) in base.iter().enumerate() {
        structure.hessian_base_rows.push(r);
        structure.hessian_base_cols.push(c);
        structure.hessian_base.insert((r, c), idx);
    }
    for k in 0..layout.horizon() {
        structure.ctrl_start.push(structure.ctrl_scatter.len());
        for &(i, j) in &structure.ctrl_hess {
            if let (Some(gi), Some(gj)) = (ctrl_global(layout, k, i), ctrl_global(layout, k, j)) {
                let idx = structure.hessian_base[&(gi, gj)];
                structure.ctrl_scatter.push(Scatter { i, j, idx });
            }
        }
    }
    structure.ctrl_start.push(structure.ctrl_scatter.len());
}

/// The inputs in a (structurally) nonzero Hessian entry of `t`, ascending, and per input
/// its position among them (`usize::MAX` if not one).
pub(super) fn active_inputs<const N: usize>(t: &Trace<N>) -> (Vec<usize>, Vec<usize>) {
    let active: Vec<usize> = (0..N).filter(|&i| t.hess[i] != 0).collect();
    let mut pos = vec![usize::MAX; N];
    for (a, &i) in active.iter().enumerate() {
        pos[i] = a;
    }
    (active, pos)
}

/// Global index of local input `l` of the control element `k` (`(u_{k-1}, u_k)`).
pub(super) fn ctrl_global(layout: &Layout, k: usize, l: usize) -> Option<usize> {
    if l < NU {
        (k >= 1).then(|| layout.control_index(k - 1) + l)
    } else {
        Some(layout.control_index(k) + l - NU)
    }
}

/// Rebuilds what depends on the user constraints: the user rows of the Jacobian pattern,
/// the user-only entries of the Hessian pattern, and the per-block Hessian scatter maps.
pub(super) fn rebuild_user_structure<const NS: usize>(
    layout: &Layout,
    user: &UserSet<NS>,
    s: &mut Structure,
) {
    rebuild_jacobian(layout, user, s);
    rebuild_hessian(layout, user, s);
}

/// The Jacobian pattern: the base entries, then the user rows and the model-owned rows.
fn rebuild_jacobian<const NS: usize>(layout: &Layout, user: &UserSet<NS>, s: &mut Structure) {
    let (mut rows, mut cols) = (s.jacobian_base_rows.clone(), s.jacobian_base_cols.clone());
    let first = layout.all_user_rows().start;
    for k in 1..=layout.horizon() {
        for row in layout.user_rows(k) {
            for j in bits(user.traces[row - first].dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + j);
            }
        }
    }
    // Model-owned rows (after the user rows, so their indices move with the user rows'
    // count): lateral acceleration of stage k over (z_k, u_k); steering rate
    // delta_k - delta_{k-1} (k = 0: delta_0 alone).
    for k in 0..layout.horizon() {
        for (row, &dep) in layout.lateral_accel_rows(k).zip(&s.lateral_dep) {
            for jj in bits(dep) {
                rows.push(row);
                cols.push(layout.state_index(k) + jj);
            }
        }
    }
    for k in 0..layout.horizon() {
        if let Some(row) = layout.steer_rate_row(k) {
            if k >= 1 {
                rows.push(row);
                cols.push(layout.control_index(k - 1) + 1);
            }
            rows.push(row);
            cols.push(layout.control_index(k) + 1);
        }
    }
    s.jacobian =
        SparsityPattern::try_new(layout.num_constraints(), layout.num_variables(), rows, cols)
            .unwrap_or_else(|_| {
                SparsityPattern::empty(layout.num_constraints(), layout.num_variables())
            });
}

/// The Hessian pattern (the base entries, then the user-only ones) and the scatter maps of
/// the blocks `k = 0..=N`.
fn rebuild_hessian<const NS: usize>(layout: &Layout, user: &UserSet<NS>, s: &mut Structure) {
    let (mut hrows, mut hcols) = (s.hessian_base_rows.clone(), s.hessian_base_cols.clone());
    let mut extra: HashMap<(usize, usize), usize> = HashMap::new();
    s.block_scatter.clear();
    s.block_start.clear();
    for k in 0..=layout.horizon() {
        s.block_start.push(s.block_scatter.len());
        let base = layout.state_index(k);
        for (i, j) in block_pattern(layout, user, s, k) {
            let key = (base + i, base + j);
            let idx = match s.hessian_base.get(&key) {
                Some(&idx) => idx,
                None => *extra.entry(key).or_insert_with(|| {
                    hrows.push(key.0);
                    hcols.push(key.1);
                    hrows.len() - 1
                }),
            };
            s.block_scatter.push(Scatter { i, j, idx });
        }
    }
    s.block_start.push(s.block_scatter.len());
    s.hessian = SparsityPattern::try_new_lower(layout.num_variables(), hrows, hcols)
        .unwrap_or_else(|_| SparsityPattern::empty(layout.num_variables(), layout.num_variables()));
}

/// The lower Hessian pattern of block `k`, local to the stage, sorted: the dynamics
/// (`k < N`), the state terms and the step's user constraints (`k >= 1`).
fn block_pattern<const NS: usize>(
    layout: &Layout,
    user: &UserSet<NS>,
    s: &Structure,
    k: usize,
) -> BTreeSet<(usize, usize)> {
    let nx = layout.nx();
    let mut local = BTreeSet::new();
    if k < layout.horizon() {
        local.extend(s.dyn_hess.iter().copied());
    }
    if k >= 1 {
        local.extend(s.state_hess.iter().copied());
        let first_row = layout.all_user_rows().start;
        for row in layout.user_rows(k) {
            let t = &user.traces[row - first_row];
            for i in 0..nx {
                for j in 0..=i {
                    if t.hessian_has(i, j) {
                        local.insert((i, j));
                    }
                }
            }
        }
    }
    local
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{data, dynamic, limits};
    use super::super::MpcTranscription;
    use crate::data::SpeedTerm;
    use corridor_models::KinematicBicycle;

    #[test]
    fn curvature_inputs_of_the_parts_are_the_nonlinear_ones() {
        // Kinematic bicycle (x, y, psi, v | a, delta): x and y enter the RK4 step linearly;
        // the speed term sees x and y (its centre-line factor exp(kappa n)), psi, v and,
        // through the velocity, delta.
        let d = data(SpeedTerm::Directional, true, 4);
        let kin = KinematicBicycle::new(2.67, 2.10, limits()).unwrap();
        let s = MpcTranscription::<_, 6>::new(kin, &d).unwrap().structure;
        assert_eq!(s.dyn_active, [2, 3, 4, 5]);
        assert_eq!(s.cost_active, [vec![0, 1], vec![0, 1, 2, 3, 5]]);
        assert_eq!(s.dyn_pos, [usize::MAX, usize::MAX, 0, 1, 2, 3]);
        // Dynamic bicycle (x, y, psi, v_x, v_y, r | a, delta): its velocity does not depend
        // on the yaw rate or the control.
        let s = MpcTranscription::<_, 8>::new(dynamic(), &d)
            .unwrap()
            .structure;
        assert_eq!(s.dyn_active, [2, 3, 4, 5, 6, 7]);
        assert_eq!(s.cost_active, [vec![0, 1], vec![0, 1, 2, 3, 4]]);
        // The speed part by the lateral offset: x and y only through it.
        let r = s
            .offset
            .expect("the dynamic bicycle allows the offset reduction");
        assert_eq!((r.position_inputs, r.active), (vec![0, 1], vec![2, 3, 4]));
        assert_eq!(r.position_grad[..3], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]);
        let kin = KinematicBicycle::new(2.67, 2.10, limits()).unwrap();
        let r = MpcTranscription::<_, 6>::new(kin, &d)
            .unwrap()
            .structure
            .offset
            .expect("the kinematic bicycle allows the offset reduction");
        assert_eq!((r.position_inputs, r.active), (vec![0, 1], vec![2, 3, 5]));
        assert_eq!(r.pos, [usize::MAX, usize::MAX, 1, 2, usize::MAX, 3]);
    }
}
