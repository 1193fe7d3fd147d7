"""Per-step cost of the Python boundary: the double lane change (SQP, no deadline) planned
from Rust (`run_scenario`, the loop of `corridor run`) and from Python with three kinds of
callables. Prints medians over every step of `repeats` closed loops.

    .venv/bin/python python/bench/boundary.py [--repeats 5]
"""
import argparse
import pathlib
import statistics
import sys
import time

import corridor
from corridor.roads import PolylineRoad

REPO = pathlib.Path(__file__).resolve().parents[2]
DLC = str(REPO / "examples" / "scenarios" / "double_lane_change.toml")
sys.path.insert(0, str(REPO / "python" / "examples"))
from double_lane_change import road as python_road  # noqa: E402


class Counted:
    """A callable that counts its calls."""

    def __init__(self, f):
        self.f, self.calls = f, 0

    def __call__(self, *args):
        self.calls += 1
        return self.f(*args)


def python_loop(speed, road, scenario):
    planner = corridor.Planner(backend="sqp", deadline=None)
    speed, road = Counted(speed), Counted(road)
    state, inside, wall = scenario.initial_state, [], []
    for _ in range(scenario.periods):
        t0 = time.perf_counter()
        plan = planner.step(state, speed, road)
        wall.append(time.perf_counter() - t0)
        inside.append(plan.step_time_s)
        state = planner.simulate(state, plan.control, planner.dt)
    calls = (speed.calls + road.calls) / scenario.periods
    return inside, wall, calls


def ms(values):
    return f"{1e3 * statistics.median(values):7.3f}"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = corridor.Scenario(DLC)
    rust = []
    for _ in range(args.repeats):
        run = corridor.run_scenario(DLC, backend="sqp", deadline=None)
        rust.append(run["metrics"]["solve_time_ms"]["median"] / 1e3)
    print(f"{'loop':<46} {'step ms':>8} {'call ms':>8} {'calls/step':>10}")
    print(f"{'Rust (run_scenario = corridor run)':<46} {ms(rust)}  (median of per-run medians)")
    variants = [
        ("Python loop, Rust road behind Python callables", scenario.desired_speed,
         scenario.driveable_corridor),
        ("Python loop, Python road (corridor.roads)", lambda x, y, k: 10.0,
         python_road.driveable_corridor),
        ("Python loop, trivial Python callables*", lambda x, y, k: 10.0,
         lambda x, y, s: scenario.driveable_corridor(x, y, s)),
    ]
    for label, speed, road in variants:
        inside, wall, calls = [], [], 0.0
        for _ in range(args.repeats):
            i, w, calls = python_loop(speed, road, scenario)
            inside += i
            wall += w
        print(f"{label:<46} {ms(inside)} {ms(wall)} {calls:10.1f}")
    print("step ms: Plan.step_time_s (inside Rust, callables included); call ms: around "
          "Planner.step in Python.\n* a lambda around the Rust road: one more Python frame per call.")


if __name__ == "__main__":
    main()
