//! Allocations of `SqpSolver::solve` and `SqpSolver::solve_into` on a problem of unchanged
//! shape after the first solve. `solve` allocates exactly the five vectors of the returned
//! `Solution` (`x`, `g` and the three multiplier vectors), which it hands out by value;
//! `solve_into` a caller-owned `Solution` allocates nothing, also on the next MPC step (new
//! initial state, new problem data, shifted warm start). Counted with this test binary's own
//! global allocator, around the solver call only (the problem's callbacks included), for full
//! SQP and RTI on HS071 and on DLC MPC steps.
mod common;

use common::{dlc_problem, transcribe, Hs071};
use corridor_nlp::{Nlp, NlpSolver, Solution, SolveStatus};
use corridor_sqp::{SqpSettings, SqpSolver};
use corridor_test_problems::alloc_count::{
    thread_allocations as allocations, ThreadCountingAllocator,
};

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

/// Whether `status` is what a working solve returns: converged, or (`rti`) the real-time
/// iteration's step.
fn works(status: SolveStatus, rti: bool) -> bool {
    if rti {
        status == SolveStatus::StepTaken
    } else {
        status.is_success()
    }
}

/// Allocations of one warm solve (after a first solve that sets everything up).
fn warm_solve_allocations(nlp: &mut dyn Nlp, settings: SqpSettings) -> (usize, u32) {
    let rti = settings.rti;
    let mut solver = SqpSolver::new(settings).unwrap();
    let first = solver.solve(nlp, None).unwrap();
    assert!(works(first.status, rti), "{:?}", first.status);
    let before = allocations();
    let s = solver.solve(nlp, Some(&first.multipliers));
    let after = allocations();
    let s = s.unwrap();
    assert!(works(s.status, rti), "{:?}", s.status);
    (after - before, solver.last_report().banded_qps)
}

#[test]
fn warm_solves_allocate_only_the_returned_solution() {
    for settings in [SqpSettings::default(), SqpSettings::rti()] {
        // HS071 from its default start: the warm solve runs QPs again (RTI: one).
        let (count, banded) = warm_solve_allocations(&mut Hs071::default(), settings.clone());
        assert!(banded > 0);
        assert_eq!(count, 5, "HS071, rti = {}", settings.rti);
    }
    for settings in [SqpSettings::default(), SqpSettings::rti()] {
        let mut nlp = transcribe(&dlc_problem(20.0, 0.3, 1.0));
        let (count, banded) = warm_solve_allocations(&mut nlp, settings.clone());
        assert!(banded > 0);
        assert_eq!(count, 5, "DLC step, rti = {}", settings.rti);
    }
}

/// Allocations of one warm `solve_into` (after a first `solve_into` into the same `out`).
fn warm_solve_into_allocations(nlp: &mut dyn Nlp, settings: SqpSettings) -> (usize, u32) {
    let rti = settings.rti;
    let mut solver = SqpSolver::new(settings).unwrap();
    let mut out = Solution::empty();
    solver.solve_into(nlp, None, &mut out).unwrap();
    assert!(works(out.status, rti), "{:?}", out.status);
    let warm = out.multipliers.clone();
    let first_x = out.x.clone();
    let before = allocations();
    let r = solver.solve_into(nlp, Some(&warm), &mut out);
    let after = allocations();
    r.unwrap();
    assert!(works(out.status, rti), "{:?}", out.status);
    assert_eq!(out.x.len(), first_x.len());
    assert_eq!(out.g.len(), nlp.num_constraints());
    assert_eq!(out.multipliers.x_upper.len(), nlp.num_variables());
    (after - before, solver.last_report().banded_qps)
}

#[test]
fn warm_solve_into_does_not_allocate() {
    for settings in [SqpSettings::default(), SqpSettings::rti()] {
        let (count, banded) = warm_solve_into_allocations(&mut Hs071::default(), settings.clone());
        assert!(banded > 0);
        assert_eq!(count, 0, "HS071, rti = {}", settings.rti);
    }
    for settings in [SqpSettings::default(), SqpSettings::rti()] {
        let mut nlp = transcribe(&dlc_problem(20.0, 0.3, 1.0));
        let (count, banded) = warm_solve_into_allocations(&mut nlp, settings.clone());
        assert!(banded > 0);
        assert_eq!(count, 0, "DLC step, rti = {}", settings.rti);
    }
}

/// The MPC case: after a first step, the next step's problem (the car 1 m further along the
/// road, new corridor samples) is loaded into the same transcription and started from the
/// previous solution shifted by one stage with its multipliers; the solve of that new problem
/// into the previous `Solution` allocates nothing, for full SQP and for the RTI feedback step.
#[test]
fn next_mpc_step_solve_into_does_not_allocate() {
    for settings in [SqpSettings::default(), SqpSettings::rti()] {
        let rti = settings.rti;
        let mut nlp = transcribe(&dlc_problem(20.0, 0.3, 1.0));
        let mut solver = SqpSolver::new(settings).unwrap();
        let mut out = Solution::empty();
        solver.solve_into(&mut nlp, None, &mut out).unwrap();
        assert!(works(out.status, rti), "{:?}", out.status);
        let f_first = out.objective;
        // Next step: new data, the previous point shifted by one stage (last stage repeated).
        nlp.update(&dlc_problem(21.0, 0.25, 1.0)).unwrap();
        let layout = nlp.layout().clone();
        let stride = layout.nx() + layout.nu();
        let mut guess = out.x.clone();
        guess.copy_within(stride..layout.num_shooting_variables(), 0);
        nlp.set_initial_guess(&guess).unwrap();
        let warm = out.multipliers.clone();
        let before = allocations();
        let r = solver.solve_into(&mut nlp, Some(&warm), &mut out);
        let after = allocations();
        r.unwrap();
        assert!(works(out.status, rti), "rti = {rti}: {:?}", out.status);
        assert!(solver.last_report().banded_qps > 0);
        // A different problem was solved (not a replay of the first one).
        assert!(out.objective != f_first);
        assert_eq!(after - before, 0, "next MPC step, rti = {rti}");
    }
}
