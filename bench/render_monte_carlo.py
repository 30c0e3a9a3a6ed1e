#!/usr/bin/python3
"""Is the reported 1 sigma honest on rendered images? A Monte Carlo over independent renders.

For each seed, rigcal-sim renders a session of the paper rig (config/paper-rig.yaml at 1/SCALE of
its image size; 20 global and 6 intrinsic sets) and rigcal-run calibrates it whole and in halves
(--sets 1-10, 11-20). Printed, per selection and camera:
  - the squared Mahalanobis distance of the camera's t_mm error against the truth, at the 3x3
    block of calibration.yaml's covariance (chi-square(3): mean 3 when the covariance is honest),
    and the RMS per axis of the error over its 1 sigma (1 when honest);
  - the calibrations whose run failed (a false "camera moved" is exit 3).
Then, for the whole calibrations, points in the volume before each camera pair (cam1-cam2 in front
of the glass, cam3-cam4 behind it) are projected by the true rig (exact pixels) and triangulated
with each calibration (Python module rigcal): the RMS per axis of the point error over the
calibration term's reported sigma.

Debian's python3 (numpy, yaml) and a build's tools and module:
  bench/render_monte_carlo.py --build build/release --out /tmp/mc --seeds 1 31
Renders and calibrations are kept in OUT and reused.
"""
import argparse
import os
import subprocess
import sys

import numpy as np
import yaml

parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
parser.add_argument("--build", default="build/release")
parser.add_argument("--out", required=True)
parser.add_argument("--seeds", nargs=2, type=int, default=[1, 31], metavar=("FIRST", "END"))
parser.add_argument("--scale", type=int, default=4)
parser.add_argument("--threads", type=int, default=2)
args = parser.parse_args()
source = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
tools = os.path.join(args.build, "calib")
sys.path.insert(0, os.path.join(args.build, "python"))
import rigcal  # noqa: E402

rig = yaml.safe_load(open(os.path.join(source, "config", "paper-rig.yaml")))
for c in rig["cameras"]:
    c["image_size"] = [c["image_size"][0] // args.scale, c["image_size"][1] // args.scale]
os.makedirs(args.out, exist_ok=True)
rig_path = os.path.join(args.out, "rig.yaml")
yaml.safe_dump(rig, open(rig_path, "w"))
selections = ["1-10", "11-20", "all"]
rows, failed = [], []
triangulated = {"cam1-cam2": [], "cam3-cam4": []}


def centre(c):
    return -np.array(c["R"]).T @ np.array(c["t_mm"])


for seed in range(*args.seeds):
    session = os.path.join(args.out, f"s{seed}")
    if not os.path.exists(os.path.join(session, "truth.yaml")):
        subprocess.run([os.path.join(tools, "rigcal-sim"), "render", "--rig", rig_path, "--out", session,
                        "--seed", str(seed), "--intrinsic-sets", "6", "--threads", str(args.threads)],
                       check=True, stdout=subprocess.DEVNULL)
    truth_file = os.path.join(session, "truth.yaml")
    truth = {c["name"]: c for c in yaml.safe_load(open(truth_file))["cameras"]}
    for sel in selections:
        out = os.path.join(session, f"calibration-{sel}")
        if not os.path.exists(os.path.join(out, "calibration.yaml")):
            run = [os.path.join(tools, "rigcal-run"), session, "--out", out, "--force", "--no-report",
                   "--no-exports", "--threads", str(args.threads)] + ([] if sel == "all" else ["--sets", sel])
            r = subprocess.run(run, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if r.returncode != 0:
                failed.append(f"seed {seed} {sel}: exit {r.returncode}: {r.stderr.strip().splitlines()[-1]}")
                continue
        cal = yaml.safe_load(open(os.path.join(out, "calibration.yaml")))
        names, M = cal["covariance"]["parameters"], np.array(cal["covariance"]["matrix"])
        for c in cal["cameras"]:
            if c["name"] == cal["master"]:
                continue
            idx = [names.index(f"{c['name']}.t{a}") for a in "xyz"]
            S = M[np.ix_(idx, idx)]
            e = np.array(c["t_mm"]) - np.array(truth[c["name"]]["t_mm"])
            rows.append((sel, c["name"], float(e @ np.linalg.solve(S, e)), e / np.sqrt(np.diag(S))))
        if sel != "all":
            continue
        estimate, exact = rigcal.Calibration.load(os.path.join(out, "calibration.yaml")), rigcal.Calibration.load(truth_file)
        sets = yaml.safe_load(open(truth_file))["sets"]
        board = np.mean([np.array(s["board_R"]) @ np.array([78.0, 72.0, 0]) + np.array(s["board_t_mm"]) for s in sets], 0)
        grid = np.array([[x, y, w] for x in (-40, 0, 40) for y in (-40, 0, 40) for w in (-20, 20)], float)
        for pair in triangulated:
            cams = pair.split("-")
            points = board + 0.3 * (np.mean([centre(truth[k]) for k in cams], 0) - board) + grid
            X, C = estimate.triangulate({k: exact.project(k, points) for k in cams}, pixel_sigma=1e-9)
            triangulated[pair].append((X - points) / np.sqrt(np.einsum("nii->ni", C)))

print(f"paper rig at 1/{args.scale} size, seeds {args.seeds[0]}..{args.seeds[1] - 1}")
print(f"{'sets':6} {'camera':7} {'N':>3} {'mean d2 (chi2(3): 3)':>21}   error / 1 sigma, RMS per axis")
for sel in selections:
    for cam in sorted({r[1] for r in rows}):
        rr = [r for r in rows if r[0] == sel and r[1] == cam]
        if rr:
            z = np.array([r[3] for r in rr])
            print(f"{sel:6} {cam:7} {len(rr):3} {np.mean([r[2] for r in rr]):21.2f}   "
                  + " ".join(f"{v:.2f}" for v in np.sqrt((z ** 2).mean(0))))
for pair, z in triangulated.items():
    if z:
        z = np.concatenate(z)
        print(f"triangulated by {pair}, exact pixels, {len(z)} points: error / calibration 1 sigma, RMS per axis: "
              + " ".join(f"{v:.2f}" for v in np.sqrt((z ** 2).mean(0))))
print(f"failed runs: {len(failed)} of {len(range(*args.seeds)) * len(selections)}")
for f in failed:
    print("  " + f)
