"""The paper's double lane change from Python: road and desired speed are Python functions;
the car is planned and simulated for 12 s and its path saved to double_lane_change.png."""
import math
import sys

import numpy as np

import corridor
from corridor.roads import PolylineRoad


def centre_line_y(x):  # the ISO 3888-style centre line of Falcone et al. (2007), m
    z1, z2 = 2.4 / 25.0 * (x - 27.19) - 1.2, 2.4 / 21.95 * (x - 56.46) - 1.2
    return 4.05 / 2.0 * (1.0 + math.tanh(z1)) - 5.7 / 2.0 * (1.0 + math.tanh(z2))


road = PolylineRoad.from_curve(lambda t: (160.0 * t, centre_line_y(160.0 * t)), 2.5, 2.5)
desired_speed = lambda x, y, k: 10.0  # noqa: E731  (m/s, as the scenario file says)


def drive(backend="sqp", deadline=None, duration_s=12.0):
    """The closed loop: the state of every period and the final one, and the plans."""
    planner = corridor.Planner(backend=backend, deadline=deadline)
    states, plans = [road.at(0.0)[:3] + (10.0,)], []
    for _ in range(round(duration_s / planner.dt)):
        plans.append(planner.step(states[-1], desired_speed, road.driveable_corridor))
        states.append(planner.simulate(states[-1], plans[-1].control, planner.dt))
    return np.array(states), plans


if __name__ == "__main__":
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    states, plans = drive()
    toml = sys.argv[1] if len(sys.argv) > 1 else "examples/scenarios/double_lane_change.toml"
    print(corridor.Scenario(toml).metrics(states, plans))  # as `corridor run` computes them
    for side in (2.5, -2.5):
        edge = [(x - side * math.sin(h), y + side * math.cos(h)) for x, y, h, _, _ in
                (road.at(s) for s in np.arange(0.0, 130.0, 0.5))]
        plt.plot(*zip(*edge), "k-")
    plt.plot(states[:, 0], states[:, 1], "b-"), plt.axis("equal"), plt.xlabel("x (m)")
    plt.savefig("double_lane_change.png", dpi=120, bbox_inches="tight")
