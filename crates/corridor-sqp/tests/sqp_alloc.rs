//! Allocations of `SqpSolver::solve` on an unchanged problem after the first solve: the only
//! ones left are the five vectors of the returned `Solution` (`x`, `g` and the three
//! multiplier vectors), which the `NlpSolver` API hands out by value. Counted with this test
//! binary's own global allocator, around the solver call only (the problem's callbacks
//! included), for full SQP and RTI on HS071 and on a DLC MPC step.
mod common;

use common::{dlc_problem, transcribe, Hs071};
use corridor_nlp::{Nlp, NlpSolver};
use corridor_sqp::{SqpSettings, SqpSolver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract for `alloc` is passed on as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract for `realloc` is passed on as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of one warm solve (after a first solve that sets everything up).
fn warm_solve_allocations(nlp: &mut dyn Nlp, settings: SqpSettings) -> (usize, u32) {
    let mut solver = SqpSolver::new(settings).unwrap();
    let first = solver.solve(nlp, None).unwrap();
    assert!(first.status.is_success(), "{:?}", first.status);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let s = solver.solve(nlp, Some(&first.multipliers));
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    let s = s.unwrap();
    assert!(s.status.is_success(), "{:?}", s.status);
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
