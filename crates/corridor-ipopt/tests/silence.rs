//! Nothing reaches stdout from Ipopt with the default settings — not on success, failure, or
//! with a hostile `ipopt.opt` in the working directory (which must also change nothing).
#![cfg(feature = "ffi")]

mod common;

use corridor_ipopt::IpoptSolver;
use corridor_nlp::{NlpSolver, SolveStatus};

#[test]
fn default_solves_print_nothing_and_ignore_ipopt_opt() {
    if common::is_child() {
        // Only in the child process: it changes the working directory.
        let dir = std::env::temp_dir().join(format!("corridor-silence-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("ipopt.opt"),
            "max_iter 1\nprint_level 5\nno_such_option 3\n",
        )
        .unwrap();
        std::env::set_current_dir(&dir).unwrap();
        let mut solver = IpoptSolver::default();
        let s = solver.solve(&mut common::Hs071::default(), None).unwrap();
        common::assert_hs071_optimal(&s); // max_iter 1 from ipopt.opt would stop it
        let s = solver
            .solve(&mut common::Infeasible::default(), None)
            .unwrap();
        assert_eq!(s.status, SolveStatus::Infeasible);
        let mut nan = common::faulty(common::Fault::Nan, 0);
        let s = solver.solve(&mut nan, None).unwrap();
        assert_eq!(s.status, SolveStatus::InvalidNumber);
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    let printed = common::stdout_of_child_test("default_solves_print_nothing_and_ignore_ipopt_opt");
    assert!(printed.is_empty(), "printed to stdout: {printed:#?}");
}
