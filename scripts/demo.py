#!/usr/bin/python3
"""Runs every built-in scenario, plots it, and prints what each shows beside the paper.

usage: scripts/demo.py --oddrive PATH --scenarios DIR --out DIR
"""
import argparse
import json
import subprocess
import sys
import textwrap
from pathlib import Path

HERE = Path(__file__).resolve().parent


def headline(s: dict) -> str:
    """One line of what the run measured."""
    parts = []
    if s["t_left_pull_s"] is not None:
        parts.append(f"left pull at {s['t_left_pull_s']:.2f} s")
    elif s["pull_throughout"]:
        parts.append("stayed in pull")
    parts.append(f"theta_c {s['theta_c_initial_deg']:.0f} -> {s['theta_c_final_deg']:.1f} deg")
    if s["pull_throughout"]:
        parts.append(f"max |gamma_err| {s['max_abs_gamma_err_deg']:.2f} deg")
    for i, h in enumerate(s["hits"], 1):
        rec = h["recovery_time_s"]
        after = f", within 1 deg {rec:.1f} s after it" if rec is not None else ""
        when = "at the end" if i == len(s["hits"]) else "when the next hit comes"
        parts.append(f"hit {i}: swung {h['max_heading_deviation_deg']:.0f} deg, "
                     f"{h['final_heading_deviation_deg']:.1f} deg off {when}{after}")
    if s["replans"]:
        parts.append(f"{s['replans']} replans, min radius {s['min_planned_radius_m']:.2f} m")
    parts.append(f"max path error {s['max_path_error_m']:.3f} m")
    return "; ".join(parts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oddrive", required=True)
    ap.add_argument("--scenarios", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = Path(args.out)
    files = sorted(Path(args.scenarios).glob("*.yaml"))
    if not files:
        print(f"demo: no scenarios in {args.scenarios}", file=sys.stderr)
        return 1
    rows = []
    for i, f in enumerate(files, 1):
        run = out / f.stem
        print(f"[{i}/{len(files)}] {f.stem} ...", flush=True)
        r = subprocess.run([args.oddrive, "simulate", str(f), "--out", str(run), "--quiet"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            return r.returncode
        p = subprocess.run([sys.executable, str(HERE / "plot_run.py"), str(run)],
                           capture_output=True, text=True)
        if p.returncode != 0:
            print(p.stderr, file=sys.stderr)
            return p.returncode
        rows.append((f.stem, json.loads((run / "summary.json").read_text()), run))

    width = 100
    print()
    print("=" * width)
    print("offset_diff_drive demo: the paper's scenarios, kinematic model".center(width))
    print("=" * width)
    for name, s, run in rows:
        print(f"\n{name}  ({s['params']}, {s['steps']} steps of {s['dt_s'] * 1e3:.0f} ms)")
        for label, text in (("measured", headline(s)), ("paper", s["paper_reports"])):
            lines = textwrap.wrap(text, width - 14)
            print(f"  {label:<10}  {lines[0]}")
            for line in lines[1:]:
                print(f"  {'':<10}  {line}")
        print(f"  {'files':<10}  {run}/{{trajectory.csv,summary.json,path.png,angles.png,velocities.png}}")
    print()
    print("Torques and friction demand (the paper's Figs. 14-16) need the dynamic model, not in "
          "this build.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
