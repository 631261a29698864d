"""The probe's view, features and interaction matrices: finite differences of s, and the
command line's `usvs features --json`."""
import json

import numpy as np
import pytest

import usvs


def folded(d, angles):
    d = d.copy()
    d[angles] = (d[angles] + np.pi / 2) % np.pi - np.pi / 2
    return d


def test_full_matrix_is_the_derivative_of_s():
    slicer = usvs.PlaneSlicer(usvs.blob(15, 0.3, 24))
    rng = np.random.default_rng(7)
    for probe, angles in (("multi", [3, 4, 5]), ("single", [2])):
        for _ in range(3):
            T = usvs.pose_from_vector(np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)]))
            v = usvs.observe(slicer, T, probe)
            assert v.missing is None
            L = v.L_full
            assert L.shape == (6, 6)
            for eps in (1e-5, 1e-6):  # the smaller step if the larger crossed a vertex
                fd = np.zeros((6, 6))
                for k in range(6):
                    dv = np.zeros(6)
                    dv[k] = eps
                    plus = usvs.observe(slicer, T @ usvs.exp_se3(dv), probe, interaction=False).s
                    minus = usvs.observe(slicer, T @ usvs.exp_se3(-dv), probe, interaction=False).s
                    fd[:, k] = folded(plus - minus, angles) / (2 * eps)
                err = np.max(np.abs(L - fd), axis=1) / np.max(np.abs(fd), axis=1)
                if err.max() < 1e-4:
                    break
            assert err.max() < 1e-4, (probe, L, fd)


def test_simplified_matrix_keeps_the_in_plane_couplings():
    # The simplified matrix drops each plane's out-of-plane entries: for the US0 features
    # (xg0, yg0, alpha0) the in-plane columns (vx, vy, wz) of the probe equal the full ones.
    v = usvs.observe(usvs.blob(15, 0.3, 16), usvs.pose_from_vector([1, 2, 0, 10, 5, 20]))
    Ls, Lf = v.L_simplified, v.L_full
    for row in (0, 1, 5):
        np.testing.assert_allclose(Ls[row, [0, 1, 5]], Lf[row, [0, 1, 5]], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Ls[row, [2, 3, 4]], 0, atol=1e-12)
    assert usvs.observe(usvs.blob(15, 0.3, 16), np.eye(4), "single").L_simplified is None


def test_extended_features():
    v = usvs.observe(usvs.blob(15, 0.3, 16), usvs.pose_from_vector([1, 2, 0, 10, 5, 20]))
    names = v.feature_names("extended")
    assert names[:6] == ["xg0", "yg0", "xg1", "alpha1", "alpha2", "alpha0"] and len(names) == 12
    assert v.feature_vector("extended").shape == (12,)
    assert v.interaction_full("extended").shape == (12, 6)
    for i, p in enumerate(v.planes):
        assert v.feature_vector("extended")[names.index(f"sqrt_a{i}")] == pytest.approx(np.sqrt(p.features.area))
    with pytest.raises(usvs.InputError):
        v.feature_vector("other")


def test_plane_rows_are_the_per_plane_interaction():
    mesh = usvs.blob(15, 0.3, 16)
    T = usvs.pose_from_vector([1, 2, 0, 10, 5, 20])
    v = usvs.observe(mesh, T)
    for i, p in enumerate(v.planes):
        rows = usvs.interaction(p.section)
        for k in ("area", "xg", "yg", "alpha", "sqrt_a", "phi1"):
            np.testing.assert_allclose(rows[k], p.interaction[k], rtol=1e-12, atol=1e-12)
        assert rows["out_of_plane"]
        # the plane's section is the mesh cut by that plane at T probe_T_plane(i)
        direct = usvs.PlaneSlicer(mesh).slice(T @ usvs.probe_T_plane(i))
        assert usvs.moments(direct).area == pytest.approx(p.moments.area, rel=1e-12)


def test_a_plane_that_misses_is_named():
    v = usvs.observe(usvs.blob(15, 0.3, 12), usvs.pose_from_vector([0, 0, 100, 0, 0, 0]))
    assert v.missing == "US0"
    with pytest.raises(usvs.InputError, match="US0 does not cut"):
        v.s


@pytest.mark.parametrize("probe", ["multi", "single"])
def test_observe_matches_usvs_features_json(cli, root, probe):
    pose = "2,-3,1,20,-10,30"
    proc = cli("features", "--mesh", "meshes/egg.ply", "--pose", pose, "--probe", probe, "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    v = usvs.observe(usvs.load_mesh(str(root / "meshes/egg.ply")), usvs.parse_pose(pose), probe)
    assert len(doc["planes"]) == len(v.planes)
    for d, p in zip(doc["planes"], v.planes):
        assert d["loops"] == len(p.section) and d["segments"] == p.section.num_segments
        for key in ("m00", "m10", "m01", "m20", "m11", "m02", "m30", "m21", "m12", "m03"):
            assert p.moments.m[int(key[1]), int(key[2])] == pytest.approx(d[key], rel=1e-9, abs=1e-9)
        for key in ("xg", "yg", "alpha", "area", "phi1", "phi2"):
            assert getattr(p.features, key) == pytest.approx(d[key], rel=1e-9, abs=1e-9)
    np.testing.assert_allclose(v.s, doc["s"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(v.L_full, doc["L_full"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(v.singular_values_full, doc["singular_values_full"], rtol=1e-9, atol=1e-9)
    if probe == "multi":
        np.testing.assert_allclose(v.L_simplified, doc["L_simplified"], rtol=1e-9, atol=1e-9)
    else:
        assert "L_simplified" not in doc
