"""corridor: trajectory planning behind the API of Soroka & Lall, from Python.

Higher-level software hands the planner three plain Python callables::

    desired_speed(x, y, k) -> float                       # m/s
    driveable_corridor(x, y, s) -> (x_c, y_c, psi_c, d_l, d_r)   # or a CorridorSample
    constraint_generator(z, k) -> list[Constraint]        # z = (x, y, psi, v)

and the planner, which alone knows the vehicle, returns a :class:`Plan` whose ``states`` and
``controls`` are numpy arrays and whose ``control`` is the one to apply::

    import corridor
    planner = corridor.Planner(vehicle="paper-car", backend="sqp")
    plan = planner.step((0.0, 0.0, 0.0, 10.0),
                        lambda x, y, k: 10.0,
                        lambda x, y, s: (x + s, 0.0, 0.0, 2.5, 2.5),
                        lambda z, k: [corridor.Constraint.keep_out_circle(40.0, -1.5, 1.5)])
    accel, steer = plan.control

Constraints are expressions of the state variables :data:`x`, :data:`y`, :data:`psi`,
:data:`v` (``(corridor.x - 40) ** 2 + corridor.y ** 2 >= 4``), which the planner
differentiates exactly. The planner itself is Rust (the extension module
``corridor._corridor``); :mod:`corridor.roads` is a road written in Python.
"""

from ._corridor import (
    BACKENDS,
    FORMULATIONS,
    VEHICLE_PRESETS,
    CallableError,
    Constraint,
    CorridorError,
    CorridorSample,
    Expr,
    InvalidInputError,
    Plan,
    Planner,
    PlanningError,
    Scenario,
    __version__,
    atan,
    atan2,
    cos,
    exp,
    ln,
    psi,
    run_scenario,
    sin,
    sqrt,
    tan,
    tanh,
    v,
    x,
    y,
)

#: The natural logarithm of an expression (an alias of :func:`ln`).
log = ln

__all__ = [
    "BACKENDS",
    "FORMULATIONS",
    "VEHICLE_PRESETS",
    "CallableError",
    "Constraint",
    "CorridorError",
    "CorridorSample",
    "Expr",
    "InvalidInputError",
    "Plan",
    "Planner",
    "PlanningError",
    "Scenario",
    "__version__",
    "atan",
    "atan2",
    "cos",
    "exp",
    "ln",
    "log",
    "psi",
    "run_scenario",
    "sin",
    "sqrt",
    "tan",
    "tanh",
    "v",
    "x",
    "y",
]
