"""usvs.register_case(path) on every case file under examples/ against `usvs register path
--json`: the same document, key by key at every level; and bad case files raise usvs.InputError
with the message the command line prints.

Every case under examples/ is run (each takes a few seconds: examples/README.md). A case is
left out only if it is named in SLOW, with the reason; none is today."""
import json
import math
import pathlib
import subprocess

import pytest

import usvs
from conftest import ROOT, cli_error, cli_path

# Wall-clock measurements differ from run to run: present, numbers >= 0, not compared.
TIMINGS = {"prepare_ms", "time_ms", "fit_ms", "ms_per_iteration", "preop_mesh_ms", "peak_rss_mb"}

# Cases too slow for the test suite (more than 30 s for `usvs register`), with their measured time.
SLOW = {}

# Cases on data that are fetched, not shipped (examples/README.md): run when the files are there.
FETCHED = {"examples/liver/": ["build/data/liver.inr.gz", "build/liver_iso50.ply"]}  # scripts/fetch-liver.sh, examples/liver/mesh.sh

CASES = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "examples").rglob("*.json"))


def compare(got, expected, where="document"):
    """Every key of `expected` in `got` and no other, the same types and values; numbers equal
    (the run is deterministic; 1e-9 relative is the tolerance that would be allowed)."""
    if isinstance(expected, dict):
        assert isinstance(got, dict), where
        assert set(got) == set(expected), f"{where}: keys {sorted(set(got) ^ set(expected))} differ"
        for k in expected:
            if k in TIMINGS:
                assert isinstance(got[k], (int, float)) and got[k] >= 0, f"{where}.{k}"
            else:
                compare(got[k], expected[k], f"{where}.{k}")
    elif isinstance(expected, list):
        assert isinstance(got, list) and len(got) == len(expected), where
        for i, (g, e) in enumerate(zip(got, expected)):
            compare(g, e, f"{where}[{i}]")
    elif isinstance(expected, bool) or expected is None or isinstance(expected, str):
        assert got == expected, f"{where}: {got!r} != {expected!r}"
    else:
        assert isinstance(got, (int, float)) and not isinstance(got, bool), where
        assert math.isclose(got, expected, rel_tol=1e-9, abs_tol=1e-12), f"{where}: {got!r} != {expected!r}"
        assert got == expected, f"{where}: {got!r} != {expected!r} (within 1e-9 but not identical)"


def test_examples_are_found():
    assert len(CASES) >= 20, CASES  # us-us, us-ct, ideal, real-spine


@pytest.mark.parametrize("case", CASES)
def test_register_case_is_usvs_register_json(case):
    if case in SLOW:
        pytest.skip(f"{case}: {SLOW[case]}")
    for prefix, files in FETCHED.items():
        missing = [f for f in files if case.startswith(prefix) and not (ROOT / f).exists()]
        if missing:
            pytest.skip(f"{case}: needs {', '.join(missing)}")
    path = str(ROOT / case)  # the document names the case as it was given
    # The command line runs beside the module (two cores: half the time).
    proc = subprocess.Popen([cli_path(), "register", path, "--json"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    got = usvs.register_case(path)
    out, err = proc.communicate(timeout=600)
    assert proc.returncode in (0, 1), err
    compare(got, json.loads(out))
    assert got["converged"] == (proc.returncode == 0)


def bad_cases(tmp):
    """Case files with one fault each: (file name, text)."""
    egg = str(ROOT / "meshes" / "egg.ply")
    return {
        "short_pose.json": json.dumps({"preop": {"mesh": egg}, "intraop": {"mesh": egg, "probe_pose": [1, 2, 3, 4, 5]},
                                       "init": [0, 0, 0, 0, 0, 0]}),
        "string_in_init.json": json.dumps({"preop": {"mesh": egg}, "intraop": {"mesh": egg, "probe_pose": [0] * 6},
                                           "init": [0, 0, 0, 0, 0, "x"]}),
        "no_preop.json": json.dumps({"intraop": {"mesh": egg, "probe_pose": [0] * 6}, "init": [0] * 6}),
        "missing_volume.json": json.dumps({"preop": {"volume": "nowhere.mha", "iso": 70},
                                           "intraop": {"mesh": egg, "probe_pose": [0] * 6}, "init": [0] * 6}),
        "truncated.json": '{"preop": {"mesh": "' + egg + '"}, "intraop": ',
    }


def test_bad_case_files_raise_the_command_lines_message(cli, tmp_path):
    for name, text in bad_cases(tmp_path).items():
        path = tmp_path / name
        path.write_text(text)
        message = cli_error(cli("register", path, "--json"))
        assert str(path) in message, message  # the message names the file
        with pytest.raises(usvs.InputError) as e:
            usvs.register_case(str(path))
        assert str(e.value) == message, name
