//! Test problems shared by the integration tests, the examples and the benchmark (which
//! include this file by path).
#![allow(dead_code)]

use corridor_nlp::{EvalError, EvalHook, Evaluation, Hooked};
use std::time::Duration;

// Each test binary uses a different subset.
#[allow(unused_imports)]
pub use corridor_test_problems::{Hs071, Infeasible, Rosenbrock, HS071_F, HS071_X};

/// Checks a solution of HS071 against the known optimum.
pub fn assert_hs071_optimal(s: &corridor_nlp::Solution) {
    assert_eq!(s.status, corridor_nlp::SolveStatus::Solved, "{s:?}");
    assert!((s.objective - HS071_F).abs() < 1e-6, "f = {}", s.objective);
    for (a, b) in s.x.iter().zip(HS071_X) {
        assert!((a - b).abs() < 1e-6, "x = {:?}", s.x);
    }
}

/// What [`Faulty`] does at its chosen call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// Return NaN as the objective value.
    Nan,
    /// Panic.
    Panic,
    /// Return an [`EvalError`].
    Error,
    /// Sleep this long in every objective evaluation (a slow problem).
    Sleep(Duration),
}

/// When and how [`Faulty`]'s objective misbehaves (the hook of a [`Hooked`] HS071).
#[derive(Clone, Debug)]
pub struct FaultHook {
    /// What goes wrong.
    pub fault: Fault,
    /// From which objective evaluation on (0 = the first).
    pub from: usize,
    /// Objective evaluations so far.
    pub calls: usize,
    /// Only this one evaluation misbehaves (otherwise all from `from` on).
    pub once: bool,
    /// The current evaluation returns NaN.
    nan_now: bool,
}

impl EvalHook for FaultHook {
    fn before(&mut self, what: Evaluation) -> Result<(), EvalError> {
        self.nan_now = false;
        if what != Evaluation::Objective {
            return Ok(());
        }
        let k = self.calls;
        self.calls += 1;
        let hit = if self.once {
            k == self.from
        } else {
            k >= self.from
        };
        if hit {
            match self.fault {
                Fault::Nan => self.nan_now = true,
                Fault::Panic => panic!("objective panicked at evaluation {k}"),
                Fault::Error => {
                    return Err(EvalError::new(
                        "objective",
                        format!("failed at evaluation {k}"),
                    ))
                }
                Fault::Sleep(d) => std::thread::sleep(d),
            }
        }
        Ok(())
    }
    fn objective_value(&mut self, f: f64) -> f64 {
        if self.nan_now {
            f64::NAN
        } else {
            f
        }
    }
}

/// HS071 whose objective misbehaves from its `hook.from`-th evaluation on (0-based).
pub type Faulty = Hooked<Hs071, FaultHook>;

/// A faulty HS071: `fault` from objective evaluation `from` on.
pub fn faulty(fault: Fault, from: usize) -> Faulty {
    Hooked::new(
        Hs071::default(),
        FaultHook {
            fault,
            from,
            calls: 0,
            once: false,
            nan_now: false,
        },
    )
}

/// Runs this test binary again as a child process for the single test `name` with
/// `CORRIDOR_CHILD=1` set, and returns the lines of its stdout that are not libtest's own
/// (so anything Ipopt printed). Panics if the child test failed.
pub fn stdout_of_child_test(name: &str) -> Vec<String> {
    let exe = std::env::current_exe().expect("test binary path");
    let out = std::process::Command::new(exe)
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env("CORRIDOR_CHILD", "1")
        .output()
        .expect("run child test");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "child test {name} failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("1 passed"),
        "child test {name} did not run: {stdout}"
    );
    let ok_line = format!("test {name} ... ok");
    stdout
        .lines()
        .filter(|l| {
            let l = l.trim_end();
            !(l.is_empty()
                || l == "running 1 test"
                || l == ok_line
                || (l.starts_with("test result: ok. 1 passed;") && l.ends_with('s')))
        })
        .map(str::to_string)
        .collect()
}

/// Whether this process is the child of [`stdout_of_child_test`].
pub fn is_child() -> bool {
    std::env::var_os("CORRIDOR_CHILD").is_some()
}
