"""The registration front door through the Python module: register_case gives the command
line's document, Registration/register reproduce it, presets and bad input."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import usvs
from conftest import cli_error

# Wall-clock measurements differ from run to run; everything else must be the same.
TIMINGS = {"prepare_ms", "time_ms", "fit_ms", "ms_per_iteration", "preop_mesh_ms", "peak_rss_mb"}


def without_timings(doc):
    return {k: v for k, v in doc.items() if k not in TIMINGS}


@pytest.mark.parametrize("case,method", [
    ("examples/us-us/pose1.json", "vvs"),
    ("examples/us-ct/pose3.json", "vvs"),
    ("examples/ideal/egg_pose1.json", "vvs"),
    ("examples/ideal/spheres_no_truth.json", "vvs"),
    ("examples/us-us/pose2.json", "icp"),
    ("examples/ideal/egg_pose1.json", "vvs-paper"),
])
def test_register_case_is_the_command_lines_document(cli, root, case, method):
    path = str(root / case)
    proc = cli("register", path, "--method", method, "--json")
    assert proc.returncode in (0, 1), proc.stderr
    expected = json.loads(proc.stdout)
    got = usvs.register_case(path, method)
    assert isinstance(got, dict)
    assert set(got) == set(expected)
    assert without_timings(got) == without_timings(expected)  # numbers identical
    assert got["converged"] == (proc.returncode == 0)
    for k in TIMINGS & set(got):
        assert got[k] >= 0


def test_register_case_bad_input_is_the_command_lines(cli, root, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"preop": {"mesh": "none.ply"}, "intraop": {"mesh": "none.ply", "probe_pose": [0,0,0,0,0,0]}, "init": [0,0,0,0,0,0]}')
    broken = tmp_path / "broken.json"
    broken.write_text('{"preop": ')
    for path, method in ((tmp_path / "missing.json", "vvs"), (bad, "vvs"), (broken, "vvs"),
                         (root / "examples/ideal/egg_pose1.json", "newton")):
        with pytest.raises(usvs.InputError) as e:
            usvs.register_case(str(path), method)
        assert str(e.value) == cli_error(cli("register", path, "--method", method, "--json"))


def test_register_case_needs_no_numpy(root):
    # A document in, a dict out: an interpreter without numpy can call it.
    code = ("import sys; sys.modules['numpy'] = None; import usvs; "
            f"d = usvs.register_case({str(root / 'examples/ideal/egg_pose1.json')!r}); print(d['status'])")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == usvs.register_case(str(root / "examples/ideal/egg_pose1.json"))["status"]


def test_presets():
    names = usvs.preset_names()
    for n in ("vvs-full", "vvs-paper", "vvs-simplified", "single", "icp", "icp-plane"):
        assert n in names
    s, full = usvs.Settings(), usvs.preset("vvs-full")
    assert s.method == full.method == "vvs"
    assert s.servo.features == full.servo.features == "extended" and s.servo.restarts == full.servo.restarts
    paper = usvs.preset("vvs-paper")
    assert (paper.servo.features, paper.servo.matrix, paper.servo.restarts) == ("paper", "full", 0)
    assert usvs.preset("vvs-simplified").servo.matrix == "simplified"
    assert usvs.preset("single").servo.probe == "single"
    assert usvs.preset("icp").method == "icp" and usvs.preset("icp-plane").method == "icp-plane"
    with pytest.raises(usvs.InputError, match="vvs-full"):
        usvs.preset("newton")
    s.servo.gain = 0.5  # settings are edited in place
    assert s.servo.gain == 0.5
    with pytest.raises(usvs.InputError):
        s.method = "newton"


def test_registration_on_ideal_sections_reaches_the_truth():
    blob = usvs.blob(15, 0.3, 24)
    truth = usvs.pose_from_vector([1, -2, 1, 10, -5, 20])
    sections = [p.section for p in usvs.observe(blob, truth).planes]
    reg = usvs.Registration(blob)
    assert reg.symmetry_axis is None
    init = truth @ usvs.pose_from_vector([4, -3, 2, 10, -8, 6])
    r = reg.register(usvs.Intraop(sections=sections), init)
    assert r.method == "vvs" and r.status == "converged" and r.converged
    e = usvs.evaluate(r, init, truth)
    assert e.final.t_mm < 1e-3 and e.final.r_deg < 1e-3
    assert e.initial.t_mm == pytest.approx(usvs.pose_error(init, truth).t_mm)
    np.testing.assert_allclose(r.history[-1].pose, r.preop_T_probe, atol=1e-12)
    assert r.fit["planes"][0]["dice"] > 0.999
    # the module-level form, and ICP on the same data
    r2 = usvs.register(reg, usvs.Intraop(sections=sections), init, "icp")
    assert r2.method == "icp" and r2.contour_points > 100
    assert usvs.pose_error(r2.preop_T_probe, truth).t_mm < usvs.pose_error(init, truth).t_mm


def test_registration_reproduces_the_ideal_egg_case(root):
    case = json.loads((root / "examples/ideal/egg_pose1.json").read_text())
    egg = usvs.load_mesh(str(root / "meshes/egg.ply"))
    truth = usvs.pose_from_vector(case["truth"])
    E = usvs.pose_from_vector(case["init_error"])
    init = truth @ np.linalg.inv(E)
    reg = usvs.Registration(usvs.Preop(mesh=egg))
    centre, direction = reg.symmetry_axis  # the egg is a body of revolution
    r = reg.register(usvs.Intraop(mesh=egg, intraop_T_probe=truth), init, "vvs")
    doc = usvs.register_case(str(root / "examples/ideal/egg_pose1.json"))
    assert r.status == doc["status"]
    np.testing.assert_allclose(usvs.pose_to_vector(r.preop_T_probe), doc["T_reg"], atol=1e-6)
    e = usvs.evaluate(r, init, truth)
    assert e.final_modulo_roll is not None
    assert e.final_modulo_roll.t_mm == pytest.approx(doc["pose_error_modulo_roll"]["t_mm"], abs=1e-6)


def test_front_door_bad_input():
    with pytest.raises(usvs.InputError, match="one of"):
        usvs.Intraop()
    with pytest.raises(usvs.InputError, match="three"):
        usvs.Intraop(sections=[])
    with pytest.raises(usvs.InputError, match="intraop_T_probe"):
        usvs.Intraop(mesh=usvs.blob(15, 0.3, 8))
    with pytest.raises(usvs.InputError, match="iso"):
        usvs.Preop(volume=usvs.Volume(np.zeros((3, 3, 3))))
    with pytest.raises(usvs.InputError, match="init"):
        usvs.Registration(usvs.blob(15, 0.3, 8)).register(usvs.Intraop(sections=[usvs.Section([])] * 3), np.zeros((4, 4)))


def test_example_script_reproduces_the_command_line(cli, root, tmp_path):
    png = tmp_path / "pose1.png"
    env = dict(os.environ, PYTHONPATH=str(pathlib.Path(usvs.__file__).resolve().parent))  # the module under test
    proc = subprocess.run([sys.executable, str(root / "examples/python/register_pose1.py"), "--out", str(png), "--json"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    expected = json.loads(cli("register", "examples/us-us/pose1.json", "--json").stdout)
    assert got["status"] == expected["status"]
    np.testing.assert_allclose(got["T_reg"], expected["T_reg"], atol=1e-6)
    assert got["pose_error"]["t_mm"] == pytest.approx(expected["pose_error"]["t_mm"], abs=1e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
