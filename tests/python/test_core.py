"""Poses, meshes and volumes through the Python module, against closed forms and the
command-line tool."""
import math

import numpy as np
import pytest

import usvs
from conftest import cli_error


def rodrigues(rotvec_deg):
    """Independent rotation-vector -> matrix (Rodrigues' formula)."""
    r = np.radians(np.asarray(rotvec_deg, float))
    theta = np.linalg.norm(r)
    if theta == 0:
        return np.eye(3)
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * K @ K


def box_mesh(lo, hi):
    """An axis-aligned box as 12 outward triangles."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    f = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return usvs.Mesh(v, np.array(f))


def test_pose_vector_is_translation_and_rotation_vector_in_degrees():
    rng = np.random.default_rng(1)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        v = np.concatenate([rng.uniform(-50, 50, 3), axis * rng.uniform(0, 179)])
        T = usvs.pose_from_vector(v)
        assert T.shape == (4, 4)
        np.testing.assert_allclose(T[:3, :3], rodrigues(v[3:]), atol=1e-12)
        np.testing.assert_allclose(T[:3, 3], v[:3], atol=1e-12)
        np.testing.assert_allclose(T[3], [0, 0, 0, 1])
        np.testing.assert_allclose(usvs.pose_to_vector(T), v, atol=1e-9)


def test_exp_log_and_pose_error():
    twist = np.array([1.0, -2.0, 0.5, 0.1, 0.2, -0.3])
    T = usvs.exp_se3(twist)
    np.testing.assert_allclose(usvs.log_se3(T), twist, atol=1e-12)
    # E = T_est^-1 T_true (docs/conventions.md): 3 mm along x and 30 deg about z.
    T_true = usvs.pose_from_vector([10, 0, 0, 0, 0, 0])
    T_est = usvs.pose_from_vector([7, 0, 0, 0, 0, 30])
    e = usvs.pose_error(T_est, T_true)
    np.testing.assert_allclose(e.components, usvs.pose_to_vector(np.linalg.inv(T_est) @ T_true), atol=1e-12)
    assert e.t_mm == pytest.approx(3.0)
    assert e.r_deg == pytest.approx(30.0)


def test_probe_planes_follow_the_conventions():
    # US1 = US0 turned -90 deg about y0: its normal is -x0; US2 = +90 deg about x0: normal -y0.
    np.testing.assert_allclose(usvs.probe_T_plane(0), np.eye(4), atol=1e-15)
    np.testing.assert_allclose(usvs.probe_T_plane(1)[:3, 2], [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(usvs.probe_T_plane(2)[:3, 2], [0, -1, 0], atol=1e-15)
    assert [usvs.plane_name(i) for i in range(3)] == ["US0", "US1", "US2"]


def test_bad_poses_raise_input_error():
    with pytest.raises(usvs.InputError, match="shape"):
        usvs.pose_to_vector(np.eye(3))
    scaled = np.diag([2.0, 1, 1, 1])
    with pytest.raises(usvs.InputError, match="not a rigid transform"):
        usvs.pose_to_vector(scaled)
    with pytest.raises(ValueError):  # InputError is a ValueError
        usvs.pose_from_vector([1, 2, 3])
    with pytest.raises(usvs.InputError):
        usvs.parse_pose("1,2,nan,0,0,0")


def test_parse_pose_is_the_command_lines(tmp_path):
    T = usvs.parse_pose("1,2,3,0,0,90")
    np.testing.assert_allclose(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    f = tmp_path / "pose.txt"
    np.savetxt(f, T)
    np.testing.assert_allclose(usvs.parse_pose(str(f)), T, atol=1e-12)


def test_mesh_from_numpy_and_back(tmp_path):
    m = box_mesh((0, 0, 0), (2, 3, 4))
    assert m.signed_volume() == pytest.approx(24.0)
    assert m.surface_area() == pytest.approx(2 * (6 + 8 + 12))
    assert usvs.check_mesh(m)["ok"]
    np.testing.assert_allclose(m.bbox_max(), [2, 3, 4])
    for ext in ("ply", "stl", "obj", "off"):
        path = tmp_path / f"box.{ext}"
        usvs.save_mesh(str(path), m)
        back = usvs.load_mesh(str(path))
        assert back.faces.shape == (12, 3) and back.faces.dtype == np.int32
        assert back.signed_volume() == pytest.approx(24.0, rel=1e-6)
        np.testing.assert_allclose(np.sort(back.vertices, axis=0), np.sort(m.vertices, axis=0), atol=1e-6)


def test_inside_out_mesh_is_oriented_on_load(tmp_path):
    m = box_mesh((0, 0, 0), (1, 1, 1))
    flipped = usvs.Mesh(m.vertices, m.faces[:, ::-1])
    assert flipped.signed_volume() == pytest.approx(-1.0)
    path = tmp_path / "flipped.ply"
    usvs.save_mesh(str(path), flipped)
    assert usvs.load_mesh(str(path)).signed_volume() == pytest.approx(1.0)


def test_mesh_errors_are_the_command_lines(cli, tmp_path):
    missing = tmp_path / "none.stl"
    with pytest.raises(usvs.InputError) as e:
        usvs.load_mesh(str(missing))
    assert str(e.value) == cli_error(cli("features", "--mesh", missing, "--pose", "0,0,0,0,0,0"))
    open_mesh = tmp_path / "open.ply"
    m = box_mesh((0, 0, 0), (1, 1, 1))
    usvs.save_mesh(str(open_mesh), usvs.Mesh(m.vertices, m.faces[:-1]))
    with pytest.raises(usvs.InputError) as e:
        usvs.load_mesh(str(open_mesh))
    assert "open" in str(e.value) or "border" in str(e.value)
    assert str(e.value) == cli_error(cli("features", "--mesh", open_mesh, "--pose", "0,0,0,0,0,0"))
    with pytest.raises(usvs.InputError, match="vertex index"):
        usvs.Mesh(m.vertices, m.faces + 100)


def oblique_direction():
    return rodrigues([10, -20, 35])


@pytest.mark.parametrize("ext", ["mha", "nrrd", "nii.gz"])
def test_volume_round_trip_with_oblique_direction(tmp_path, ext):
    rng = np.random.default_rng(2)
    data = rng.integers(0, 200, size=(4, 5, 6)).astype(np.float32)  # [k, j, i]
    spacing, origin, direction = [0.5, 0.7, 1.3], [-10.0, 4.0, 2.5], oblique_direction()
    vol = usvs.Volume(data, spacing, origin, direction)
    assert vol.size == (6, 5, 4)
    # voxel (i, j, k) sits at origin + direction (spacing * (i, j, k))
    ijk = np.array([4.0, 1.0, 2.0])  # inside: sample() is trilinear between voxel centres
    np.testing.assert_allclose(vol.to_world(ijk), origin + direction @ (np.array(spacing) * ijk), atol=1e-12)
    np.testing.assert_allclose(vol.to_index(vol.to_world(ijk)), ijk, atol=1e-12)
    assert vol.sample(vol.to_world(ijk)) == pytest.approx(data[2, 1, 4])
    path = tmp_path / f"v.{ext}"
    usvs.save_volume(str(path), vol)
    back = usvs.load_volume(str(path))
    np.testing.assert_array_equal(back.data, data)
    np.testing.assert_allclose(back.spacing, spacing, atol=1e-6)
    np.testing.assert_allclose(back.origin, origin, atol=1e-5)
    np.testing.assert_allclose(back.direction, direction, atol=1e-6)


def test_volume_data_is_a_view_indexed_kji():
    vol = usvs.Volume(np.zeros((3, 4, 5)))
    vol.data[1, 2, 3] = 7  # voxel i = 3, j = 2, k = 1
    assert vol.sample(vol.to_world([3, 2, 1])) == 7
    with pytest.raises(usvs.InputError):
        usvs.Volume(np.zeros((2, 3)))
    with pytest.raises(usvs.InputError):
        usvs.Volume(np.zeros((2, 3, 4)), spacing=[1, 0, 1])


def test_volume_errors(tmp_path):
    with pytest.raises(usvs.InputError, match="none.mha"):
        usvs.load_volume(str(tmp_path / "none.mha"))
    bad = tmp_path / "bad.nrrd"
    bad.write_text("NRRD0004\ntype: float\n")
    with pytest.raises(usvs.InputError, match="bad.nrrd"):
        usvs.load_volume(str(bad))
