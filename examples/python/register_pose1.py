#!/usr/bin/env python3
"""Registers the case examples/us-us/pose1.json through the library, as
`usvs register examples/us-us/pose1.json` does, and plots the convergence into a PNG.

Run from the repository root, after a build:

    PYTHONPATH=build/python python3 examples/python/register_pose1.py --out pose1.png

The case file's descriptions are turned into the library's: the preoperative volume
segmented at its iso value (usvs.Preop), the intraoperative volume imaged at its probe pose
and segmented (usvs.Intraop), the start from Table I's initial error E = init^-1 truth
(docs/conventions.md). One usvs.Registration prepares the preoperative side; register() runs
the recommended method (preset "vvs"), the one the command line runs by default.
"""
import argparse
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import usvs  # noqa: E402

CASE = pathlib.Path(__file__).resolve().parents[1] / "us-us" / "pose1.json"


def rigid_inverse(T):
    R, t = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3], Ti[:3, 3] = R.T, -R.T @ t
    return Ti


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="register_pose1.png", help="the convergence plot (PNG)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    args = ap.parse_args()

    case = json.loads(CASE.read_text())
    here = CASE.parent
    p, q = case["preop"], case["intraop"]
    preop = usvs.Preop(volume=usvs.load_volume(str(here / p["volume"])), iso=p["iso"], facet_size_mm=p["facet_size"])
    intraop = usvs.Intraop(volume=usvs.load_volume(str(here / q["volume"])),
                           intraop_T_probe=usvs.pose_from_vector(q["probe_pose"]), iso=q["iso"], pixel_mm=q["pixel_mm"])
    truth = usvs.pose_from_vector(case["truth"])  # preop_T_probe, the true pose
    init = truth @ rigid_inverse(usvs.pose_from_vector(case["init_error"]))

    registration = usvs.Registration(preop)
    result = registration.register(intraop, init, usvs.preset("vvs"))
    ev = usvs.evaluate(result, init, truth)

    # The convergence: |s - s*| and the pose error against the truth, per iteration. The
    # egg is a body of revolution: its roll is unobservable, so the error is also shown with
    # the roll factored out (what the data can tell).
    k = np.array([it.k for it in result.history])
    errors = [usvs.pose_error(it.pose, truth) for it in result.history]
    axis = result.axis
    modulo = [usvs.pose_error_modulo_roll(it.pose, truth, axis)[0] for it in result.history] if axis else []
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4))
    a0.semilogy(k, result.error_norms)
    a0.set(xlabel="iteration", ylabel="|s - s*| (the paper's six features)", title=f"{result.status} after {result.iterations} iterations (attempt {result.restarts} kept)")
    a1.plot(k, [e.t_mm for e in errors], label="translation (mm)")
    a1.plot(k, [e.r_deg for e in errors], label="rotation (deg)")
    if modulo:
        a1.plot(k, [e.r_deg for e in modulo], "--", label="rotation without the roll (deg)")
    a1.set(xlabel="iteration", ylabel="pose error against the truth", title="examples/us-us/pose1.json")
    a1.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)

    summary = {
        "status": result.status,
        "iterations": result.iterations,
        "T_reg": usvs.pose_to_vector(result.preop_T_probe).tolist(),
        "pose_error": {"t_mm": ev.final.t_mm, "r_deg": ev.final.r_deg},
        "initial_pose_error": {"t_mm": ev.initial.t_mm, "r_deg": ev.initial.r_deg},
    }
    if ev.final_modulo_roll:
        summary["pose_error_modulo_roll"] = {"t_mm": ev.final_modulo_roll.t_mm, "r_deg": ev.final_modulo_roll.r_deg}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{result.status} after {result.iterations} iterations; T_reg {np.round(summary['T_reg'], 3).tolist()}")
        print(f"pose error {ev.final.t_mm:.3f} mm, {ev.final.r_deg:.3f} deg (initial {ev.initial.t_mm:.3f} mm, "
              f"{ev.initial.r_deg:.3f} deg)")
        if ev.final_modulo_roll:
            print(f"without the unobservable roll: {ev.final_modulo_roll.t_mm:.3f} mm, {ev.final_modulo_roll.r_deg:.3f} deg")
        print(f"convergence plot: {args.out}")


if __name__ == "__main__":
    main()
