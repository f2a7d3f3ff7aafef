"""The limit gate: nothing formatted or written past a limit or with a NaN; the slow-down
fit (exact time scaling, §4.5) and what it cannot fix."""

import dataclasses
import types

import numpy as np
import pytest
from conftest import R_FORWARD, mapped, pen_path, robot

from planner import robots
from planner.errors import InputError, LimitError
from planner.export import check_exportable, export_plan, fit_limits
from planner.mj import mjtf
from planner.robots.mapping.limits import check_limits
from planner.robots.model.limits import Limits

FAST = 0.15   # s: the 1.2 s pen path eight times faster breaks the speed limits


def remapper(name, duration, limits=None, dt=2e-3):
    times, pts = pen_path(name)
    calls = []

    def remap(s):
        calls.append(s)
        pos = mjtf(times * (duration * s / times[-1]), pts)
        return robots.map_trajectory(robot(name), pos, R_FORWARD, dt=dt,
                                     **({} if limits is None else {"limits": limits}))
    remap.calls = calls
    return remap


def test_a_plan_within_limits_passes(arm):
    check_exportable(mapped(arm))


def test_a_too_fast_plan_is_refused_with_one_line_per_violation(arm, tmp_path, monkeypatch):
    from planner.export import pipeline

    def reached(*args, **kwargs):
        raise AssertionError("a formatter was reached past a limit")
    for f in ("instructions", "format_tp", "format_rapid", "format_xml", "format_joints_csv"):
        monkeypatch.setattr(pipeline, f, reached)
    jt = remapper(arm, FAST)(1.0)
    assert not jt.report.ok
    with pytest.raises(LimitError) as info:
        check_exportable(jt)
    message = str(info.value)
    lines = message.split("\n")[1:]
    assert len(lines) == len(jt.report.violations) >= 1
    in_time_order = sorted(jt.report.violations, key=lambda v: (v.t_start, v.joint))
    assert in_time_order[0] == jt.report.first()     # the one the error's time names
    for line, v in zip(lines, in_time_order, strict=True):
        assert f"t={v.t_peak:.4f} s" in line and f"J{v.joint} " in line
        assert f"value {np.degrees(v.value):.6g} deg/s" in line
        assert f"limit ±{np.degrees(abs(v.limit)):.6g} deg/s" in line
    first = jt.report.first()
    assert info.value.time == first.t_start and info.value.joint == first.joint
    out = tmp_path / "build"
    with pytest.raises(LimitError):
        export_plan(jt, out, name="FAST")
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("field", ["q", "qd", "tau", "times"])
def test_nan_anywhere_is_refused_before_any_file(field, tmp_path):
    jt = mapped("abb_irb120")
    arr = np.array(getattr(jt, field), dtype=float)
    arr.reshape(-1)[arr.size // 2] = np.nan
    bad = dataclasses.replace(jt, **{field: arr})
    with pytest.raises(InputError, match=f"{field}.*finite"):
        check_exportable(bad)
    with pytest.raises(InputError):
        export_plan(bad, tmp_path / "out", name="NAN")
    assert not (tmp_path / "out").exists()


def test_speed_limits_fit_by_their_peak_ratio(arm):
    remap = remapper(arm, FAST)
    before = remap(1.0).report
    ratio = float(before.peak_ratio["velocity"].max())
    fit = fit_limits(remap, rtol=1e-3)
    # speeds scale as 1/s exactly: the factor is the peak ratio (up to the sampling grid)
    assert fit.factor == pytest.approx(ratio, rel=5e-3)
    assert fit.joint_trajectory.report.ok
    assert fit.joint_trajectory.times[-1] == pytest.approx(FAST * fit.factor, abs=2e-3)
    assert not remap(fit.factor / (1 + 2e-3)).report.ok       # the smallest, within rtol
    assert "slowed down" in fit.summary()
    assert f"{len(fit.evaluations)} slow-downs tried, each re-mapped" in fit.summary()


def test_acceleration_limits_fit_by_the_square_root_of_their_ratio():
    name = "abb_irb120"
    a_max = 40.0                                   # rad/s², a user limit
    limits = Limits.of(robot(name), velocity=False, acceleration=a_max)
    remap = remapper(name, 0.6, limits=limits)
    before = remap(1.0).report
    assert before.of_kind("acceleration") and not before.of_kind("velocity")
    ratio = float(before.peak_ratio["acceleration"].max())
    fit = fit_limits(remap, rtol=1e-3)
    assert fit.factor == pytest.approx(np.sqrt(ratio), rel=5e-3)


def test_torque_limits_are_fitted_by_remapping():
    name = "fanuc_lrmate200ic"
    jt0 = mapped(name)
    gravity = np.abs(robot(name).gravity_torques(jt0.q)).max(axis=0)
    # J2 and J3 (the joints gravity loads) a little above their gravity load, N·m
    tau_max = np.full(6, 1e3)
    tau_max[1:3] = 1.2 * gravity[1:3]
    limits = Limits.of(robot(name), velocity=False, torque=tau_max)
    remap = remapper(name, 0.4, limits=limits)
    assert remap(1.0).report.of_kind("torque")
    fit = fit_limits(remap, rtol=2e-3)
    assert fit.joint_trajectory.report.ok and fit.factor > 1
    assert not remap(fit.factor / (1 + 4e-3)).report.ok
    # torques do not scale as 1/s² (gravity does not scale): not the naive square root
    naive = np.sqrt(float(remap(1.0).report.peak_ratio["torque"].max()))
    assert abs(fit.factor / naive - 1) > 0.05
    # gravity alone above the limit cannot be fixed by slowing down
    tau_max[1:3] = 0.9 * gravity[1:3]
    limits = Limits.of(robot(name), velocity=False, torque=tau_max)
    with pytest.raises(LimitError, match="gravity"):
        fit_limits(remapper(name, 1.2, limits=limits), max_factor=4)


def test_position_limits_cannot_be_fixed_by_time_scaling():
    name = "fanuc_lrmate200ic"
    jt = mapped(name)
    q = np.array(jt.q)
    q[:, 0] += 2.9                                 # J1 beyond ±170°
    report = check_limits(robot(name), jt.times, q, jt.qd)
    calls = []

    def remap(s):
        calls.append(s)
        return types.SimpleNamespace(report=report)
    with pytest.raises(LimitError, match="position limits cannot be fixed by time scaling"):
        fit_limits(remap)
    assert calls == [1.0]


def test_a_plan_already_within_limits_needs_no_slow_down():
    remap = remapper("abb_irb120", 1.2)
    fit = fit_limits(remap)
    assert fit.factor == 1.0 and remap.calls == [1.0] and "no slow-down" in fit.summary()
