"""A road written in Python: a centre line sampled by arc length, with corridor widths.

:class:`PolylineRoad` is a ``driveable_corridor`` for the planner, built from any centre-line
curve. It follows the arithmetic of the Rust scenarios' road (``corridor_sim::road::Road``:
a dense polyline resampled every 0.1 m, the closest segment by projection, straight
extensions beyond both ends), so that the same curve gives the same corridor, bit for bit.
"""

from __future__ import annotations

import bisect
import math
from typing import Callable, Tuple

import numpy as np

#: Arc-length spacing of the resampled centre line, m.
SPACING_M = 0.1
#: Points of the dense polyline a curve is first sampled at.
DENSE = 20_000


def wrap_angle(a: float) -> float:
    """``a`` wrapped to ``(-pi, pi]``, rad."""
    w = a % math.tau
    return w - math.tau if w > math.pi else w


class PolylineRoad:
    """A centre line of points ``(s, x, y, heading)`` with left and right widths (m).

    ``driveable_corridor(x, y, s)`` projects ``(x, y)`` onto the centre line and returns the
    corridor ``s`` m further along it, as ``(x_c, y_c, psi_c, d_l, d_r)``.
    """

    def __init__(self, s, x, y, heading, left, right):
        self.s = [float(v) for v in s]
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.heading = np.asarray(heading, dtype=float)
        self.left = np.asarray(left, dtype=float)
        self.right = np.asarray(right, dtype=float)
        if len(self.s) < 2 or any(b <= a for a, b in zip(self.s, self.s[1:])):
            raise ValueError("a road needs at least two points with increasing s")
        self._s = np.asarray(self.s)
        self._dx = self.x[1:] - self.x[:-1]
        self._dy = self.y[1:] - self.y[:-1]
        self._len2 = self._dx * self._dx + self._dy * self._dy
        n = len(self._len2)
        self._t_min = np.zeros(n)
        self._t_min[0] = -np.inf
        self._t_max = np.ones(n)
        self._t_max[-1] = np.inf
        # The planner asks for all samples of a step from the same measured (x, y): the
        # projection of the last point asked for is kept.
        self._last = (math.nan, math.nan, 0.0, 0.0)

    @classmethod
    def from_curve(
        cls, curve: Callable[[float], Tuple[float, float]], left: float, right: float
    ) -> "PolylineRoad":
        """The road along ``curve(t) -> (x, y)`` for ``t`` in ``[0, 1]`` (m), resampled every
        :data:`SPACING_M` of arc length, with constant widths ``left`` and ``right`` (m)."""
        dense = [curve(i / DENSE) for i in range(DENSE + 1)]
        cumulative = [0.0]
        total = 0.0
        for (ax, ay), (bx, by) in zip(dense, dense[1:]):
            total += math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
            cumulative.append(total)
        if not total > SPACING_M:
            raise ValueError("the curve is shorter than one sample spacing")
        points = []
        j = 0
        for i in range(math.floor(total / SPACING_M) + 2):
            target = min(i * SPACING_M, total)
            while j + 2 < len(dense) and cumulative[j + 1] < target:
                j += 1
            seg = cumulative[j + 1] - cumulative[j]
            f = min(max((target - cumulative[j]) / seg, 0.0), 1.0) if seg > 0.0 else 0.0
            (ax, ay), (bx, by) = dense[j], dense[j + 1]
            heading = math.atan2(by - ay, bx - ax)
            if not points or target > points[-1][0]:
                points.append((target, ax + f * (bx - ax), ay + f * (by - ay), heading))
            if target >= total:
                break
        s, x, y, h = zip(*points)
        return cls(s, x, y, h, [left] * len(s), [right] * len(s))

    def at(self, s: float) -> Tuple[float, float, float, float, float]:
        """The centre-line point ``(x, y, heading, left, right)`` at arc length ``s`` (m),
        interpolated; straight along the first or last heading beyond the ends."""
        last = len(self.s) - 1
        for end, limit in ((0, s <= self.s[0]), (last, s >= self.s[last])):
            if limit:
                d = s - self.s[end]
                h = float(self.heading[end])
                return (float(self.x[end]) + d * math.cos(h), float(self.y[end]) + d * math.sin(h),
                        h, float(self.left[end]), float(self.right[end]))
        i = min(max(bisect.bisect_right(self.s, s) - 1, 0), last - 1)
        f = (s - self.s[i]) / (self.s[i + 1] - self.s[i])
        lerp = lambda a: float(a[i]) + f * (float(a[i + 1]) - float(a[i]))  # noqa: E731
        dh = wrap_angle(float(self.heading[i + 1]) - float(self.heading[i]))
        return (lerp(self.x), lerp(self.y), float(self.heading[i]) + f * dh,
                lerp(self.left), lerp(self.right))

    def project(self, x: float, y: float) -> Tuple[float, float]:
        """``(s, lateral)``: the arc length of the closest centre-line point (m; beyond the
        ends on their straight extensions) and the signed offset from it (m, left positive).
        Of equally close segments the first."""
        if (x, y) == self._last[:2]:
            return self._last[2], self._last[3]
        ex, ey = x - self.x[:-1], y - self.y[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.clip((ex * self._dx + ey * self._dy) / self._len2, self._t_min, self._t_max)
        px, py = self.x[:-1] + t * self._dx, self.y[:-1] + t * self._dy
        d2 = (x - px) * (x - px) + (y - py) * (y - py)
        d2[~(self._len2 > 0.0)] = np.inf
        i = int(np.argmin(d2))
        length = math.sqrt(float(self._len2[i]))
        dx, dy = float(self._dx[i]), float(self._dy[i])
        lateral = (dx * float(ey[i]) - dy * float(ex[i])) / length
        self._last = (x, y, self.s[i] + float(t[i]) * length, lateral)
        return self._last[2], lateral

    def driveable_corridor(self, x: float, y: float, s: float):
        """The corridor ``s`` m ahead of the point of the centre line closest to ``(x, y)``:
        ``(x_c, y_c, psi_c, d_l, d_r)``."""
        return self.at(self.project(x, y)[0] + s)

    __call__ = driveable_corridor
