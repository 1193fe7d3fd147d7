"""What a careless callable gets: an exception naming the callable and k, never a crash;
and the GIL and the planner's lock across threads."""

import threading

import numpy as np
import pytest

import corridor
from conftest import straight_road, ten

START = (0.0, 0.5, 0.0, 10.0)


def failing_after(n, value):
    """A corridor that raises ValueError on its n-th call."""
    calls = []

    def corridor_fn(x, y, s):
        calls.append(s)
        if len(calls) >= n:
            raise ValueError("the map server is down")
        return value(x, y, s)

    return corridor_fn


def test_an_exception_in_the_corridor_names_it_k_and_s_and_keeps_its_cause():
    planner = corridor.Planner(deadline=None)
    with pytest.raises(corridor.CallableError) as info:
        planner.step(START, ten, failing_after(3, straight_road))
    message = str(info.value)
    assert "`driveable_corridor` raised ValueError: the map server is down" in message
    assert "at horizon step" in message and "s = " in message
    assert isinstance(info.value.__cause__, ValueError)
    assert isinstance(info.value, corridor.InvalidInputError)
    assert isinstance(info.value, corridor.CorridorError)


def test_an_exception_in_the_desired_speed_names_it_and_k():
    def speed(x, y, k):
        if k == 7:
            raise RuntimeError("no speed limit known")
        return 10.0

    with pytest.raises(corridor.CallableError, match=r"`desired_speed` raised RuntimeError.*step 7.*k = 7"):
        corridor.Planner(deadline=None).step(START, speed, straight_road)


def test_an_exception_in_the_constraint_generator_names_it_and_k():
    def constraints(z, k):
        if k == 4:
            raise KeyError("obstacle list")
        return []

    with pytest.raises(corridor.CallableError, match=r"`constraint_generator` raised KeyError.*step 4"):
        corridor.Planner(deadline=None).step(START, ten, straight_road, constraints)


@pytest.mark.parametrize(
    "speed, road, constraints, pattern",
    [
        (lambda x, y, k: "fast", straight_road, None, r"`desired_speed` raised TypeError.*returned str"),
        (ten, lambda x, y, s: (x + s, 0.0), None, r"`driveable_corridor` raised TypeError.*tuple"),
        (ten, lambda x, y, s: None, None, r"`driveable_corridor` raised TypeError.*NoneType"),
        (ten, straight_road, lambda z, k: 3, r"`constraint_generator` raised TypeError.*int"),
        (ten, straight_road, lambda z, k: [corridor.x], r"returned Expr as item 0.*g <= 0"),
    ],
)
def test_a_wrong_return_type_is_a_callable_error(speed, road, constraints, pattern):
    with pytest.raises(corridor.CallableError, match=pattern):
        corridor.Planner(deadline=None).step(START, speed, road, constraints)


def test_values_that_cannot_be_planned_with_are_invalid_input():
    planner = corridor.Planner(deadline=None)
    with pytest.raises(corridor.InvalidInputError, match="not finite"):
        planner.step(START, ten, lambda x, y, s: (x + s, 0.0, 0.0, float("nan"), 2.5))
    with pytest.raises(corridor.InvalidInputError, match="desired speed"):
        planner.step(START, lambda x, y, k: float("inf"), straight_road)
    with pytest.raises(corridor.InvalidInputError, match="psi"):
        planner.step((0.0, 0.0, float("nan"), 10.0), ten, straight_road)


def test_the_planner_stays_usable_after_a_failed_step():
    planner = corridor.Planner(deadline=None)
    for _ in range(3):
        with pytest.raises(corridor.CallableError):
            planner.step(START, ten, failing_after(1, straight_road))
    plan = planner.step(START, ten, straight_road)
    fresh = corridor.Planner(deadline=None).step(START, ten, straight_road)
    assert plan.status == "solved"
    np.testing.assert_array_equal(plan.states, fresh.states)


def test_a_keyboard_interrupt_is_raised_as_it_is():
    def interrupted(x, y, k):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        corridor.Planner(deadline=None).step(START, interrupted, straight_road)


def test_a_wrong_state_is_a_type_or_value_error_before_planning():
    planner = corridor.Planner(deadline=None)
    with pytest.raises((TypeError, ValueError)):
        planner.step((1.0, 2.0), ten, straight_road)
    with pytest.raises(TypeError, match="`driveable_corridor` must be callable"):
        planner.step(START, ten, "not callable")
    with pytest.raises(TypeError, match="`constraint_generator` must be callable"):
        planner.step(START, ten, straight_road, [])


def closed_loop(planner, steps=8):
    state, out = START, []
    for _ in range(steps):
        plan = planner.step(state, ten, straight_road)
        out.append(plan.states.copy())
        state = planner.simulate(state, plan.control, planner.dt)
    return out


def test_planners_in_threads_give_the_serial_results():
    serial = closed_loop(corridor.Planner(deadline=None))
    results = [None] * 3

    def run(i):
        results[i] = closed_loop(corridor.Planner(deadline=None))

    threads = [threading.Thread(target=run, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        for a, b in zip(r, serial):
            np.testing.assert_array_equal(a, b)


def test_one_planner_shared_by_threads_serialises_its_steps():
    planner = corridor.Planner(deadline=None)
    errors, plans = [], []

    def run():
        try:
            for _ in range(5):
                plans.append(planner.step(START, ten, straight_road))
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=run) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(plans) == 20
    assert all(p.status == "solved" for p in plans)


def test_the_gil_is_released_while_the_planner_runs():
    # A Python thread counts while a whole scenario runs in Rust (no Python callables): with
    # the GIL held it could not count at all until the run returned.
    from conftest import DLC

    counting, count = threading.Event(), [0]

    def counter():
        while not counting.is_set():
            count[0] += 1

    t = threading.Thread(target=counter)
    t.start()
    before = count[0]
    corridor.run_scenario(str(DLC), backend="sqp", deadline=None)
    during = count[0] - before
    counting.set()
    t.join()
    assert during > 1000


def test_a_callable_may_wait_for_another_python_thread():
    # The step runs without the GIL and each callable takes it back: a callable that waits
    # for another Python thread does not deadlock the step.
    ready = threading.Event()

    def waiting_road(x, y, s):
        assert ready.wait(timeout=10), "the other thread did not run"
        return straight_road(x, y, s)

    planner = corridor.Planner(deadline=None)
    result = []
    worker = threading.Thread(target=lambda: result.append(planner.step(START, ten, waiting_road)))
    worker.start()
    threading.Timer(0.05, ready.set).start()
    worker.join(timeout=30)
    assert result and result[0].status == "solved"
