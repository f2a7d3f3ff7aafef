"""Seeded primitives for the composition tests: a line, a loop, an infinity sign (the
shapes of the seed's Fig. 4.8 and 4.11), and random smooth curves."""

from __future__ import annotations

import numpy as np

from planner.mj import chord_times, mjto
from planner.primitives import Primitive


def make_primitive(name, points, duration=1.0, *, optimal=True, **kwargs):
    points = np.asarray(points, dtype=float)
    times = chord_times(points, duration)
    if optimal:
        times = mjto(points, duration, times=times).breaks
    return Primitive(name=name, times=times, points=points, **kwargs)


def line(length=0.2, n=6, duration=0.8):
    s = np.linspace(0, 1, n)
    return make_primitive("line", np.c_[length * s, 0.05 * s**2, 0 * s], duration)


def loop(radius=0.05, n=13, duration=1.2):
    a = np.linspace(0, 2 * np.pi, n)
    pts = np.c_[radius * np.sin(a) + 0.02 * a / (2 * np.pi), radius * (1 - np.cos(a)), 0 * a]
    return make_primitive("loop", pts, duration)


def infinity(size=0.08, n=17, duration=1.5):
    a = np.linspace(0, 2 * np.pi, n)
    pts = np.c_[size * np.sin(a), size * np.sin(a) * np.cos(a), 0 * a]
    return make_primitive("infinity", pts, duration)


def random_primitive(rng, name="p", n=10, duration=1.0, **kwargs):
    s = np.linspace(0, 1, n)
    pts = np.zeros((n, 3))
    for axis in range(3):
        for k in range(1, 4):
            pts[:, axis] += rng.normal() * 0.04 / k * np.sin(k * np.pi * s + rng.uniform(0, 6))
    pts[:, 0] += 0.1 * s
    return make_primitive(name, pts, duration, optimal=False, **kwargs)
