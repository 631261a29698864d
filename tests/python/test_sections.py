"""Sections, moments and features through the Python module, against closed forms."""
import math

import numpy as np
import pytest

import usvs
from test_core import box_mesh


def rect(x0, x1, y0, y1):
    """Counter-clockwise rectangle."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def rect_moment(x0, x1, y0, y1, i, j):
    return (x1 ** (i + 1) - x0 ** (i + 1)) / (i + 1) * (y1 ** (j + 1) - y0 ** (j + 1)) / (j + 1)


def test_moments_of_a_rectangle_are_the_closed_forms():
    M = usvs.moments([rect(1, 4, -2, 3)])
    for i in range(4):
        for j in range(4 - i):
            assert M.m[i, j] == pytest.approx(rect_moment(1, 4, -2, 3, i, j), rel=1e-12, abs=1e-12)
    assert M.area == pytest.approx(15)
    assert (M.xg, M.yg) == (pytest.approx(2.5), pytest.approx(0.5))
    # central moments of a w x h rectangle: mu20 = w^3 h / 12, mu02 = w h^3 / 12, odd ones zero
    assert M.mu[2, 0] == pytest.approx(27 * 5 / 12)
    assert M.mu[0, 2] == pytest.approx(3 * 125 / 12)
    for i, j in ((1, 1), (3, 0), (2, 1), (1, 2), (0, 3)):
        assert abs(M.mu[i, j]) < 1e-9


def test_moments_of_the_unit_triangle():
    # integral of x^i y^j over the simplex (0,0), (1,0), (0,1) is i! j! / (i + j + 2)!
    M = usvs.moments([np.array([[0, 0], [1, 0], [0, 1]], float)])
    for i in range(4):
        for j in range(4 - i):
            expected = math.factorial(i) * math.factorial(j) / math.factorial(i + j + 2)
            assert M.m[i, j] == pytest.approx(expected, rel=1e-12)


def test_holes_subtract_and_reversed_loops_negate():
    outer, hole = rect(0, 10, 0, 6), rect(2, 5, 1, 4)[::-1]  # the hole clockwise
    M = usvs.moments([outer, hole])
    for i in range(4):
        for j in range(4 - i):
            expected = rect_moment(0, 10, 0, 6, i, j) - rect_moment(2, 5, 1, 4, i, j)
            assert M.m[i, j] == pytest.approx(expected, rel=1e-12)
    assert usvs.moments([outer[::-1]]).area == pytest.approx(-60)


def test_features_of_a_turned_rectangle():
    w, h, theta = 8.0, 3.0, math.radians(25)
    R = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    pts = rect(-w / 2, w / 2, -h / 2, h / 2) @ R.T + [3, -1]
    f = usvs.features_of(usvs.moments([pts]))
    assert (f.xg, f.yg, f.area) == (pytest.approx(3), pytest.approx(-1), pytest.approx(w * h))
    assert f.alpha == pytest.approx(theta)  # the long axis
    mu20, mu02 = w ** 3 * h / 12, w * h ** 3 / 12
    assert f.phi1 == pytest.approx(-mu20 * mu02 / (mu20 - mu02) ** 2)


def test_box_sections_are_exact():
    mesh = box_mesh((-1, -2, -3), (4, 5, 6))  # 5 x 7 x 9 mm
    slicer = usvs.PlaneSlicer(mesh)
    assert slicer.num_faces == 12
    # the plane z = 1 turned 30 deg about z: the 5 x 7 rectangle, centred at (1.5, 1.5), in a turned frame
    theta = math.radians(30)
    O_T_plane = usvs.pose_from_vector([0.5, 0.2, 1, 0, 0, 30])
    s = slicer.slice(O_T_plane)
    assert len(s) == 1 and s.loops[0].shape[1] == 2 and s.normals[0].shape == (len(s.loops[0]), 3)
    assert s.num_segments == len(s.loops[0])
    f = usvs.features_of(usvs.moments(s))
    assert f.area == pytest.approx(35, rel=1e-12)
    centre = np.linalg.inv(O_T_plane) @ [1.5, 1.5, 1, 1]
    assert (f.xg, f.yg) == (pytest.approx(centre[0]), pytest.approx(centre[1]))
    # the long side (7 mm, along the object's y) is at 90 - 30 deg in the plane frame
    assert f.alpha == pytest.approx(math.pi / 2 - theta)
    # every normal is a face normal of the box, in the plane (its z component is zero)
    n = np.vstack(s.normals)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(n[:, 2], 0, atol=1e-12)
    # a plane beyond the box sees nothing
    assert slicer.slice(usvs.pose_from_vector([0, 0, 7, 0, 0, 0])).empty


def test_sphere_sections_approach_the_circle():
    R, n = 10.0, 24
    sphere = usvs.geodesic_sphere(n)
    mesh = usvs.Mesh(sphere.vertices * R + [1, 2, 3], sphere.faces)
    slicer = usvs.PlaneSlicer(mesh)
    rng = np.random.default_rng(4)
    for _ in range(5):
        h = rng.uniform(-8, 8)
        O_T_plane = usvs.pose_from_vector(np.concatenate([rng.uniform(-3, 3, 3), rng.normal(size=3) * 40]))
        # move the plane to distance h from the centre along its normal
        c_plane = (np.linalg.inv(O_T_plane) @ [1, 2, 3, 1])[:3]
        O_T_plane[:3, 3] += O_T_plane[:3, 2] * (c_plane[2] - h)
        c_plane = (np.linalg.inv(O_T_plane) @ [1, 2, 3, 1])[:3]
        assert c_plane[2] == pytest.approx(h)
        r = math.sqrt(R * R - h * h)
        s = slicer.slice(O_T_plane)
        assert len(s) == 1
        d = np.linalg.norm(s.loops[0] - c_plane[:2], axis=1)
        assert d.max() <= r * (1 + 1e-9)  # an inscribed polygon
        assert d.min() >= r * 0.99
        f = usvs.features_of(usvs.moments(s))
        assert f.area == pytest.approx(math.pi * r * r, rel=0.01)
        assert f.area < math.pi * r * r
        assert math.hypot(f.xg - c_plane[0], f.yg - c_plane[1]) < 0.01 * r


def test_section_errors():
    with pytest.raises(usvs.InputError, match="shape"):
        usvs.moments([np.zeros((4, 3))])
    with pytest.raises(usvs.InputError):
        usvs.moments("not loops")
    with pytest.raises(usvs.InputError, match="a usvs.Mesh"):
        usvs.observe("egg.ply", np.eye(4))
