"""The module as a user sees it: names and stubs, planner steps, expressions, constraints."""

import ast
import pathlib

import numpy as np
import pytest

import corridor
from conftest import straight_road, ten

START = (0.0, 0.5, 0.0, 10.0)


def stub_names():
    """The public names the type stubs declare."""
    tree = ast.parse((pathlib.Path(corridor.__file__).parent / "__init__.pyi").read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_every_stub_name_exists_on_the_module_and_every_export_has_a_stub():
    stubbed = stub_names()
    helpers = {"SpeedClamp", "ScenarioRun"}  # typing-only dict shapes
    missing = sorted(n for n in stubbed - helpers if not hasattr(corridor, n))
    assert not missing, f"stubbed but not on the module: {missing}"
    unstubbed = sorted(set(corridor.__all__) - stubbed)
    assert not unstubbed, f"exported without a stub: {unstubbed}"


def test_stub_methods_exist_on_the_classes():
    tree = ast.parse((pathlib.Path(corridor.__file__).parent / "__init__.pyi").read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and hasattr(corridor, node.name):
            cls = getattr(corridor, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"


def test_everything_public_has_a_docstring():
    for name in corridor.__all__:
        obj = getattr(corridor, name)
        if callable(obj):
            assert obj.__doc__, name
    for cls in (corridor.Planner, corridor.Plan, corridor.Expr, corridor.Constraint, corridor.Scenario):
        for attr, value in vars(cls).items():
            if not attr.startswith("_"):
                assert getattr(value, "__doc__", None), f"{cls.__name__}.{attr}"


def test_names_the_build_offers():
    assert "sqp" in corridor.BACKENDS and "ipopt" in corridor.BACKENDS
    assert set(corridor.FORMULATIONS) == {"default", "paper"}
    assert "paper-car" in corridor.VEHICLE_PRESETS


def test_a_step_returns_numpy_arrays_and_a_control_to_apply():
    planner = corridor.Planner(deadline=None)
    assert (planner.horizon, planner.dt, planner.backend) == (30, 0.075, "sqp")
    plan = planner.step(START, ten, straight_road)
    assert isinstance(plan.states, np.ndarray) and plan.states.shape == (31, 4)
    assert plan.controls.shape == (30, 2) and plan.lateral_accel.shape == (30,)
    assert tuple(plan.states[0]) == START
    assert plan.control == tuple(plan.controls[0])
    assert plan.status == "solved" and not plan.is_fallback
    assert plan.fallback_kind is None and plan.fallback_reason is None
    assert plan.iterations > 0 and plan.step_time_s > 0 and np.isfinite(plan.objective)
    # Drives back towards the centre line: y decreases along the plan.
    assert plan.states[-1, 1] < START[1]


def test_a_numpy_state_and_a_corridor_sample_are_accepted():
    planner = corridor.Planner(deadline=None)
    plan = planner.step(np.array(START), ten,
                        lambda x, y, s: corridor.CorridorSample(x + s, 0.0, 0.0, 2.5, 2.5))
    reference = corridor.Planner(deadline=None).step(START, ten, straight_road)
    np.testing.assert_array_equal(plan.states, reference.states)


def test_a_keep_out_circle_is_avoided():
    # The obstacle's own size; the planner keeps the car's body clear of it (a 1.85 m wide
    # car passes a 1 m circle reaching 1 m into the 5 m road).
    planner = corridor.Planner(deadline=None)
    obstacle = corridor.Constraint.keep_out_circle(20.0, 2.0, 1.0)
    plan = planner.step((0.0, 0.0, 0.0, 10.0), ten, straight_road, lambda z, k: [obstacle])
    assert not plan.is_fallback
    assert all(obstacle.evaluate(z) <= 1e-6 for z in plan.states[1:])


def test_expressions_build_constraints_that_the_planner_keeps():
    x, y = corridor.x, corridor.y
    g = (x - 12.0) ** 2 + y ** 2 >= 1.5 ** 2
    assert isinstance(g, corridor.Constraint) and g.kind == "custom"
    assert g.evaluate((12.0, 0.0, 0.0, 0.0)) == pytest.approx(2.25)
    planner = corridor.Planner(deadline=None)
    plan = planner.step((0.0, 0.0, 0.0, 10.0), ten, straight_road, lambda z, k: [g])
    assert all(g.evaluate(z) <= 1e-6 for z in plan.states[1:])


def test_expression_operators_and_functions_evaluate_as_python_does():
    x, y, psi, v = corridor.x, corridor.y, corridor.psi, corridor.v
    z = (0.3, -1.2, 0.7, 4.0)
    cases = [
        (x + 1, 1.3), (1 + x, 1.3), (x - y, 1.5), (2 - y, 3.2), (x * v, 1.2), (3 * y, -3.6),
        (v / 2, 2.0), (1 / v, 0.25), (-y, 1.2), (+x, 0.3), (v ** 3, 64.0), (v ** -1, 0.25),
        (corridor.sin(psi), np.sin(0.7)), (corridor.cos(psi), np.cos(0.7)),
        (corridor.tan(psi), np.tan(0.7)), (corridor.atan(x), np.arctan(0.3)),
        (corridor.exp(x), np.exp(0.3)), (corridor.ln(v), np.log(4.0)), (corridor.log(v), np.log(4.0)),
        (corridor.sqrt(v), 2.0), (corridor.tanh(y), np.tanh(-1.2)),
        (corridor.atan2(y, x), np.arctan2(-1.2, 0.3)), (corridor.Expr(2.5), 2.5),
    ]
    for e, expected in cases:
        assert isinstance(e, corridor.Expr)
        assert e.evaluate(z) == pytest.approx(expected, rel=1e-14), repr(e)
    assert (x <= y).evaluate(z) == pytest.approx(1.5) and (x >= y).evaluate(z) == pytest.approx(-1.5)
    assert (0 >= x).evaluate(z) == pytest.approx(0.3)  # reflected: x <= 0
    assert corridor.Constraint(x - 1).evaluate(z) == pytest.approx(-0.7)


def test_expressions_refuse_what_they_cannot_mean():
    with pytest.raises(TypeError, match="integer power"):
        corridor.x ** 0.5
    with pytest.raises(TypeError, match="truth value"):
        bool(corridor.x <= 0)
    with pytest.raises(TypeError, match="truth value"):
        bool(corridor.x)
    with pytest.raises(TypeError, match="Expr or a number"):
        corridor.x + "1"
    with pytest.raises(ValueError, match="finite"):
        corridor.x + float("nan")
    deep = corridor.x
    with pytest.raises(ValueError, match="levels"):
        for _ in range(300):
            deep = corridor.sin(deep)


def test_typed_constraints_mirror_the_rust_api():
    z = (10.0, 1.0, 0.0, 5.0)
    stop = corridor.Constraint.stop_line(40.0, 0.0, 0.0)
    assert stop.kind == "stop_line" and stop.evaluate(z) == pytest.approx(-30.0)
    gap = corridor.Constraint.min_gap_behind(20.0, 0.0, 0.0, 5.0)
    assert gap.kind == "min_gap_behind" and gap.evaluate(z) == pytest.approx(-5.0)
    half = corridor.Constraint.half_plane(0.0, 1.0, 2.0)
    assert half.kind == "half_plane" and half.evaluate(z) == pytest.approx(-1.0)
    circle = corridor.Constraint.keep_out_circle(10.0, 0.0, 2.0)
    assert circle.kind == "keep_out_circle" and circle.evaluate(z) == pytest.approx(3.0)
    assert circle.g.evaluate(z) == pytest.approx(3.0)
    with pytest.raises(ValueError, match="radius"):
        corridor.Constraint.keep_out_circle(0.0, 0.0, float("inf"))


def test_names_and_numbers_are_checked():
    with pytest.raises(ValueError, match="backend"):
        corridor.Planner(backend="simplex")
    with pytest.raises(ValueError, match="formulation"):
        corridor.Planner(formulation="clever")
    with pytest.raises(ValueError, match="neither a preset"):
        corridor.Planner(vehicle="no-such-car")
    with pytest.raises(ValueError, match="comfort_weight"):
        corridor.Planner(comfort_weight=-1.0)
    with pytest.raises(ValueError, match="deadline"):
        corridor.Planner(deadline="soon")
    with pytest.raises(ValueError, match="milliseconds"):
        corridor.Planner(deadline=0)
    with pytest.raises(TypeError):
        corridor.Planner(deadline=True)
    for deadline in ("period", None, "off", 50, 12.5):
        corridor.Planner(deadline=deadline)
    planner = corridor.Planner()
    with pytest.raises(ValueError, match="dt"):
        planner.simulate(START, (0.0, 0.0), 0.0)


def test_vehicles_by_preset_and_by_file():
    repo = pathlib.Path(__file__).resolve().parents[2]
    sedan = corridor.Planner(vehicle="sedan", deadline=None)
    snow = corridor.Planner(vehicle=str(repo / "examples" / "vehicles" / "sedan_snow.toml"), deadline=None)
    assert "snow" in snow.vehicle and sedan.vehicle != snow.vehicle
    plan = snow.step(START, ten, straight_road)
    assert plan.states.shape == (31, 4)
    with pytest.raises(ValueError, match="kinematic"):
        snow.simulate(START, plan.control, 0.075)


def test_simulate_is_the_plant_of_corridor_run():
    planner = corridor.Planner(deadline=None)
    nxt = planner.simulate((0.0, 0.0, 0.0, 10.0), (1.0, 0.0), 0.075)
    assert nxt[0] == pytest.approx(0.75 + 0.5 * 0.075 ** 2) and nxt[3] == pytest.approx(10.075)
    # Saturated at the vehicle's limits, as the actuators are.
    fast = planner.simulate((0.0, 0.0, 0.0, 10.0), (1e6, 0.0), 0.075)
    assert fast[3] < 11.0


def test_a_fallback_is_flagged_with_its_reason():
    # A keep-out circle that fills the whole corridor right ahead: no feasible plan.
    wall = corridor.Constraint.keep_out_circle(6.0, 0.0, 20.0)
    planner = corridor.Planner(deadline=None)
    plan = planner.step((0.0, 0.0, 0.0, 10.0), ten, straight_road, lambda z, k: [wall])
    assert plan.is_fallback and plan.status.startswith("fallback-")
    assert plan.fallback_kind in ("previous-plan", "braking") and plan.fallback_reason
    assert np.all(np.isfinite(plan.controls))


def test_desired_speed_beyond_the_vehicle_is_clamped_and_reported():
    planner = corridor.Planner(deadline=None)
    plan = planner.step(START, lambda x, y, k: 500.0, straight_road)
    clamp = plan.desired_speed_clamped
    assert clamp is not None and clamp["requested"] == 500.0 and clamp["used"] < 500.0
