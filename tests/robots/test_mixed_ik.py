"""Mixed IK (§5.3): analytic far from singularities, RMR where ω_ps exceeds its threshold,
continuous across the switches, with the RMR intervals reported."""

import numpy as np
import pytest
from _paths import near_singular_line, robot, wrist_path

from planner.errors import InputError, UnreachableError
from planner.robots.mapping.choice import choose_offline
from planner.robots.mapping.dls import singularity_measures
from planner.robots.mapping.mixed_ik import mixed_ik
from planner.tolerances import JUMP_THRESHOLD


@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_far_from_singularities_it_is_the_analytic_solution(name):
    r = robot(name)
    t = np.linspace(0, 2, 1001)
    q = np.stack([0.3 * np.sin(t), 0.2 + 0.1 * t, 0.1 * np.cos(t), 0.4 * t,
                  1.1 + 0.1 * np.sin(t), 0.3 * t], axis=1)
    X = r.fk(q)
    m = mixed_ik(r, t, X, q_start=q[0])
    assert m.omega_ps.max() < m.omega_ps_max and not m.rmr_active.any() and not m.intervals
    np.testing.assert_allclose(m.q, choose_offline(r, t, X, q_start=q[0]).q_free, atol=0)


@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_switches_at_the_threshold_and_stays_continuous(name):
    r = robot(name)
    t, q = wrist_path(0.01)
    X = r.fk(q)
    m = mixed_ik(r, t, X, q_start=q[0], switch="omega_ps")
    assert len(m.intervals) == 1 and 0.05 < m.rmr_fraction < 0.9
    # RMR starts exactly where the analytic solution's ω_ps first exceeds the threshold.
    ps_an = singularity_measures(r.jacobian(q)).omega_ps
    first = int(np.argmax(m.rmr_active))
    last = len(t) - 1 - int(np.argmax(m.rmr_active[::-1]))
    assert ps_an[first] > m.omega_ps_max >= ps_an[first - 1]
    assert (ps_an[:first] <= m.omega_ps_max).all()
    # ... and hands back at the first sample where ω_ps is below it again.
    assert m.omega_ps[last + 1] <= m.omega_ps_max < m.omega_ps[last]
    assert m.intervals[0] == (pytest.approx(t[first]), pytest.approx(t[last]))
    assert (m.branch[m.rmr_active] == -1).all() and (m.branch[~m.rmr_active] >= 0).all()
    # Continuous: no step at the switches larger than the path's own steps nearby.
    steps = np.abs(np.diff(m.q, axis=0)).max(axis=1)
    ref = np.abs(np.diff(q, axis=0)).max(axis=1)
    np.testing.assert_array_less(steps, 1.01 * ref + 1e-9)
    # Undamped RMR of the full pose is the exact IK: identical to the analytic joints.
    assert not m.damped.any() and m.converged.all()
    np.testing.assert_allclose(m.q, q, atol=1e-8)
    assert m.position_error.max() < 1e-9 and m.rotation_error.max() < 1e-9
    assert "RMR from t=" in m.summary()


def test_through_a_near_singular_wrist_damping_and_the_speed_cap_bound_the_joints():
    """The straight line of test_rmr (constant orientation, 1 mrad from q5 = 0) demands
    330 rad/s of q4 and q6 from the analytic IK. Damped RMR keeps the joints finite and
    continuous; with the robot's speed limits as a cap they stay within them, at the price
    of a recorded tracking error, and the exact pose is recovered afterwards."""
    r = robot("fanuc_lrmate200ic")
    t, X, analytic = near_singular_line()
    dt = t[1] - t[0]
    v_an = np.abs(np.diff(analytic, axis=0)).max(axis=0) / dt
    plain = mixed_ik(r, t, X, q_start=analytic[0])
    capped = mixed_ik(r, t, X, q_start=analytic[0], max_joint_speed=r.velocity_limits)
    for m in (plain, capped):
        assert m.damped.any() and m.rmr_active[m.damped].all()
        v = np.abs(np.diff(m.q, axis=0)).max(axis=0) / dt
        assert v.max() < 0.7 * v_an.max() and v.max() * dt < JUMP_THRESHOLD
        assert m.position_error.max() < 5e-3 and m.rotation_error.max() < 1e-3
        assert m.position_error[-50:].max() < 1e-9 and m.converged[-50:].all()
    v = np.abs(np.diff(capped.q, axis=0)).max(axis=0) / dt
    assert (v <= r.velocity_limits * (1 + 1e-9)).all()


def test_damping_near_a_singularity_costs_accuracy_on_a_smooth_joint_path():
    """The ω_ps rule switches on proximity, not on need: poses made from a smooth joint path
    that passes 0.2 mrad from q5 = 0 are followed exactly (0.6 rad/s) by the analytic IK,
    while the damped RMR deviates (recorded) and catches up faster."""
    r = robot("fanuc_lrmate200ic")
    t, q = wrist_path(2e-4)
    X = r.fk(q)
    m = mixed_ik(r, t, X, q_start=q[0])
    assert m.damped.any()
    assert 1e-6 < m.position_error.max() < 1e-3
    assert m.position_error[~m.rmr_active].max() < 1e-9
    assert np.abs(np.diff(m.q, axis=0)).max() < JUMP_THRESHOLD


def test_lower_threshold_means_more_rmr():
    r = robot("abb_irb120")
    t, q = wrist_path(0.05, n=801)
    X = r.fk(q)
    a = mixed_ik(r, t, X, q_start=q[0], switch="omega_ps", omega_ps_max=50)
    b = mixed_ik(r, t, X, q_start=q[0], switch="omega_ps", omega_ps_max=25)
    assert b.rmr_fraction > a.rmr_fraction
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)


def test_unreachable_pose_and_bad_arguments():
    r = robot("abb_irb120")
    t, q = wrist_path(0.05, n=101)
    X = r.fk(q)
    X[60, 0, 3] += 2.0
    with pytest.raises(UnreachableError) as info:
        mixed_ik(r, t, X)
    assert info.value.time == pytest.approx(t[60])
    with pytest.raises(InputError, match="omega_ps_max"):
        mixed_ik(r, t, r.fk(q), omega_ps_max=0)
    with pytest.raises(InputError, match="branch"):
        mixed_ik(r, t, r.fk(q), branch="closest")


@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_default_switch_is_on_the_condition_number_before_damping(name):
    """By default RMR takes over where ω_cond of the analytic solution first exceeds ω_max/2
    and hands back where it is below again; a well-conditioned stretch stays analytic even
    where the seed's ω_ps rule would switch."""
    from planner.robots.mapping.dls import OMEGA_MAX
    from planner.robots.mapping.mixed_ik import SWITCH_CONDITION

    assert SWITCH_CONDITION == OMEGA_MAX / 2
    r = robot(name)
    t, q = wrist_path(1e-3)
    X = r.fk(q)
    m = mixed_ik(r, t, X, q_start=q[0])
    cond = singularity_measures(r.jacobian(q)).condition
    assert cond.max() > SWITCH_CONDITION  # the path does need the switch
    assert m.switch == "condition" and len(m.intervals) == 1
    first = int(np.argmax(m.rmr_active))
    last = len(t) - 1 - int(np.argmax(m.rmr_active[::-1]))
    assert cond[first] > SWITCH_CONDITION >= cond[first - 1]
    assert (cond[~m.rmr_active] <= SWITCH_CONDITION * (1 + 1e-9)).all()
    assert m.condition[last + 1] <= SWITCH_CONDITION
    seed_rule = mixed_ik(r, t, X, q_start=q[0], switch="omega_ps")
    assert m.rmr_fraction < seed_rule.rmr_fraction
    np.testing.assert_allclose(m.q, seed_rule.q, atol=1e-8)  # same joints, less RMR
    assert "condition > 500" in m.summary()


def test_switch_arguments_are_checked():
    r = robot("abb_irb120")
    t, q = wrist_path(0.05, n=11)
    X = r.fk(q)
    with pytest.raises(InputError, match="^switch: unknown switching rule"):
        mixed_ik(r, t, X, switch="sometimes")
    with pytest.raises(InputError, match="^switch_condition: a condition number is at least 1"):
        mixed_ik(r, t, X, switch_condition=0.5)
    with pytest.raises(InputError, match="^switch_condition: must be positive"):
        mixed_ik(r, t, X, switch_condition=float("nan"))
