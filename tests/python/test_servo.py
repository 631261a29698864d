"""The servo loop through the Python module: it reaches known goals, says when it cannot,
and takes its options as a ServoOptions or as keywords."""
import numpy as np
import pytest

import usvs


@pytest.fixture(scope="module")
def blob():
    return usvs.PlaneSlicer(usvs.blob(15, 0.3, 24))


def test_multi_plane_servo_reaches_the_goal(blob):
    goal = usvs.pose_from_vector([1, -2, 1, 10, -5, 20])
    start = goal @ usvs.pose_from_vector([3, 2, -2, 8, -6, 5])
    r = usvs.servo(blob, start, goal)
    assert r.status == "converged" and r.success
    e = usvs.pose_error(r.pose, goal)
    assert e.t_mm < 1e-3 and e.r_deg < 1e-3
    # the history: the paper's s at each iteration, the last pose the result's
    assert len(r.history) >= 2 and r.iterations >= len(r.history) - 1
    assert r.error_norms[0] > 1 and r.error_norms[-1] < 1e-6
    np.testing.assert_allclose(r.history[-1].pose, r.pose, atol=1e-12)
    np.testing.assert_allclose(r.history[-1].s, usvs.observe(blob, r.pose).s, atol=1e-9)
    assert r.singular_values.shape == (6,) and r.unobservable == ""


def test_options_as_keywords_or_object(blob):
    goal = usvs.pose_from_vector([1, -2, 1, 10, -5, 20])
    start = goal @ usvs.pose_from_vector([3, 2, -2, 8, -6, 5])
    o = usvs.ServoOptions()
    o.matrix, o.max_iterations, o.keep_history = "simplified", 3, False
    r1 = usvs.servo(blob, start, goal, o)
    r2 = usvs.servo(blob, start, goal, matrix="simplified", max_iterations=3, keep_history=False)
    assert r1.status == r2.status == "max_iterations"
    assert r1.iterations == r2.iterations == 3 and r1.history == []
    np.testing.assert_array_equal(r1.pose, r2.pose)
    with pytest.raises(usvs.InputError, match="unknown option 'speed'"):
        usvs.servo(blob, start, goal, speed=2)
    with pytest.raises(usvs.InputError, match="matrix must be full, simplified"):
        o.matrix = "diagonal"


def test_servo_to_a_desired_view_from_sections(blob):
    # The goal given as what the planes see (sections in their frames), as in registration.
    goal = usvs.pose_from_vector([0, 1, -1, -15, 10, 5])
    sections = [p.section for p in usvs.observe(blob, goal).planes]
    desired = usvs.desired_from_sections(sections)
    r = usvs.servo(blob, goal @ usvs.pose_from_vector([2, -2, 2, 5, 5, -5]), desired, features="extended", restarts=4)
    assert r.status == "converged"
    assert usvs.pose_error(r.pose, goal).t_mm < 1e-3


def test_the_roll_of_a_body_of_revolution_is_unobservable():
    egg = usvs.ellipsoid(20, 12, 12, 24)
    centre, direction = usvs.revolution_axis(egg)
    np.testing.assert_allclose(np.abs(direction), [1, 0, 0], atol=1e-3)
    np.testing.assert_allclose(centre, 0, atol=1e-6)
    assert usvs.revolution_axis(usvs.blob(15, 0.3, 16)) is None
    goal = usvs.pose_from_vector([2, 1, 0, 20, 10, 30])
    start = goal @ usvs.pose_from_vector([2, -1, 1, 5, -4, 3])
    # Without the axis the loop drives the roll too, which the facets make barely observable:
    # it does not claim convergence.
    r = usvs.servo(egg, start, goal, features="extended")
    assert r.status != "converged" and r.unobservable != ""
    assert r.singular_values[5] < 1e-2 * r.singular_values[0]
    # Given the axis, the roll is left alone and named; the five other motions match (turned
    # about its axis, the faceted ellipsoid's sections change a little: a looser invariant check).
    q = usvs.servo(egg, start, goal, symmetry=(centre, direction), features="extended", invariant_tolerance=1e-4)
    assert q.status == "unobservable", q.status  # matched, up to the roll
    assert "rotation about the object's axis" in q.unobservable
    e, roll = usvs.pose_error_modulo_roll(q.pose, goal, (centre, direction))
    assert e.t_mm < 1e-2 and e.r_deg < 1e-2


def test_servo_bad_input(blob):
    goal = usvs.pose_from_vector([1, -2, 1, 10, -5, 20])
    with pytest.raises(usvs.InputError, match="misses"):
        usvs.servo(blob, usvs.pose_from_vector([0, 0, 200, 0, 0, 0]), goal)
    with pytest.raises(usvs.InputError, match="start"):
        usvs.servo(blob, np.ones((4, 4)), goal)
