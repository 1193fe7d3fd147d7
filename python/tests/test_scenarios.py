"""Scenario files from Python against `corridor run`, and the double-lane-change example."""

import importlib.util
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import corridor
from conftest import DLC, REPO, SCENARIOS

EXAMPLE = REPO / "python" / "examples" / "double_lane_change.py"


def timing_free(metrics):
    """The metrics without the wall-clock ones (which differ from run to run)."""
    return {k: v for k, v in metrics.items() if not any(t in k for t in ("time", "ms", "seconds"))}


def assert_metrics_equal(a, b, tol=1e-9):
    a, b = timing_free(a), timing_free(b)
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], float) and isinstance(b[key], (int, float)):
            assert math.isclose(a[key], b[key], rel_tol=0, abs_tol=tol), (key, a[key], b[key])
        else:
            assert a[key] == b[key], (key, a[key], b[key])


def cli_metrics(cli, tmp_path, scenario, *args):
    out = tmp_path / "cli"
    subprocess.run([cli, "run", str(scenario), "--out", str(out), *args], check=True,
                   capture_output=True, text=True)
    (summary,) = out.glob("*.summary.json")
    data = json.loads(summary.read_text())
    for label in ("scenario", "formulation", "comfort_weight", "backend", "deadline_ms",
                  "footprint", "lookahead_s"):
        data.pop(label)
    return data


def load_example():
    spec = importlib.util.spec_from_file_location("double_lane_change", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_python_double_lane_change_matches_corridor_run(corridor_cli, tmp_path):
    example = load_example()
    states, plans = example.drive(backend="sqp", deadline=None)
    scenario = corridor.Scenario(str(DLC))
    assert len(plans) == scenario.periods == 160
    metrics = scenario.metrics(states, plans)
    expected = cli_metrics(corridor_cli, tmp_path, DLC, "--backend", "sqp", "--deadline", "off")
    assert_metrics_equal(metrics, expected)
    assert metrics["fallbacks"] == 0 and metrics["max_corridor_violation_m"] == 0.0


def test_the_python_road_is_the_scenario_road():
    road = load_example().road
    scenario = corridor.Scenario(str(DLC))
    assert road.at(0.0)[:3] == scenario.initial_state[:3]
    for x, y, s in [(0.0, 0.0, 0.75), (30.0, 1.0, 5.0), (61.3, 3.2, 12.0), (150.0, -2.0, 30.0), (-5.0, 0.3, 1.0)]:
        assert road.driveable_corridor(x, y, s) == scenario.driveable_corridor(x, y, s)


def test_the_example_runs_as_a_script_and_saves_its_plot(tmp_path):
    pytest.importorskip("matplotlib")
    subprocess.run([sys.executable, str(EXAMPLE), str(DLC)], cwd=tmp_path, check=True,
                   capture_output=True, text=True)
    png = tmp_path / "double_lane_change.png"
    assert png.exists() and png.stat().st_size > 10_000


@pytest.mark.parametrize("name, backend", [("double_lane_change", "sqp"), ("obstacle", "ipopt"),
                                           ("stop_sign", "sqp")])
def test_run_scenario_is_corridor_run(corridor_cli, tmp_path, name, backend):
    path = SCENARIOS / f"{name}.toml"
    run = corridor.run_scenario(str(path), backend=backend, deadline=None)
    expected = cli_metrics(corridor_cli, tmp_path, path, "--backend", backend, "--deadline", "off")
    assert_metrics_equal(run["metrics"], expected, tol=0.0)
    p = len(run["status"])
    assert run["time"].shape == (p + 1,) and run["states"].shape == (p + 1, 4)
    assert run["controls"].shape == (p, 2) and run["backend"] == backend
    assert run["deadline_ms"] is None
    assert run["lookahead_s"] == 2.25, "the paper's horizon, as corridor run"
    assert run["metrics"]["final_speed_mps"] == run["states"][-1, 3]


def test_run_scenario_options(tmp_path):
    run = corridor.run_scenario(str(DLC), formulation="paper", comfort_weight=10.0, vehicle="sedan",
                                deadline="period")
    assert run["formulation"] == "paper" and run["comfort_weight"] == 10.0
    assert run["deadline_ms"] == pytest.approx(75.0)
    with pytest.raises(ValueError, match="scenario|No such file|read"):
        corridor.run_scenario(str(tmp_path / "missing.toml"))


def test_scenario_metrics_check_their_input():
    scenario = corridor.Scenario(str(DLC))
    plan = corridor.Planner(deadline=None).step(scenario.initial_state, scenario.desired_speed,
                                                scenario.driveable_corridor)
    with pytest.raises(ValueError, match="final state"):
        scenario.metrics([scenario.initial_state], [plan])
    m = scenario.metrics(np.array([scenario.initial_state] * 2), [plan])
    assert m["status_counts"] == {"solved": 1}
