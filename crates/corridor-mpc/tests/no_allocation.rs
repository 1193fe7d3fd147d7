//! The per-evaluation path (f, grad f, g, Jacobian values, Hessian values, and the
//! diagnostics) allocates nothing on the heap.

mod common;

use common::*;
use corridor_api::{Constraint, Expr, State};
use corridor_mpc::Nlp;
use corridor_test_problems::alloc_count::{
    thread_allocations as allocations, ThreadCountingAllocator,
};

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

#[test]
fn evaluations_do_not_allocate() {
    let mut data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 30, 1.0);
    for step in &mut data.steps {
        step.constraints
            .push(Constraint::keep_out_circle(40.0, 0.0, 2.0));
        step.constraints.push(Constraint::custom(
            Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin(),
        ));
    }
    let mut nlp = transcribe(&data);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let w = random_point(nlp.layout(), &data, &mut Rng::new(1));
    let mut grad = vec![0.0; n];
    let mut g = vec![0.0; m];
    let mut jac = vec![0.0; nlp.jacobian_pattern().nnz()];
    let mut hess = vec![0.0; nlp.hessian_pattern().nnz()];
    let lambda = vec![0.3; m];
    let before = allocations();
    for _ in 0..3 {
        nlp.objective(&w).unwrap();
        nlp.objective_gradient(&w, &mut grad).unwrap();
        nlp.constraints(&w, &mut g).unwrap();
        nlp.jacobian_values(&w, &mut jac).unwrap();
        nlp.hessian_values(&w, 1.0, &lambda, &mut hess).unwrap();
        nlp.cost_terms(&w).unwrap();
        nlp.max_violation(&w).unwrap();
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in the evaluation path");
}
