#!/usr/bin/python3
"""Runs every built-in scenario, plots it, and prints what each shows beside the paper.
OUT/NAME/ holds each run (CSV, summary.json, plots), OUT/summary.json all the summaries and the
paper's section 8.1 figures beside ours, OUT/reversal_dynamics.png the torques and friction.

usage: scripts/demo.py --oddrive PATH --scenarios DIR --out DIR
"""
import argparse
import json
import math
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
    for i, h in enumerate(s["disturbances"], 1):
        rec = h["recovery_time_s"]
        after = f", within 1 deg {rec:.1f} s after it" if rec is not None else ""
        when = "at the end" if i == len(s["disturbances"]) else "when the next one comes"
        parts.append(f"{h['kind']} {i}: swung {h['max_heading_deviation_deg']:.0f} deg, "
                     f"{h['final_heading_deviation_deg']:.1f} deg off {when}{after}")
    if s["replans"]:
        parts.append(f"{s['replans']} replans, min radius {s['min_planned_radius_m']:.2f} m")
    if s["t_caster_departed_s"] is not None and s["model"] != "kinematic":
        parts.append(f"caster left beta(0) at {s['t_caster_departed_s']:.2f} s")
    if "peak_wheel_torque_nm" in s:
        left, right = s["peak_torque_left_nm"], s["peak_torque_right_nm"]
        side = "right" if right["value"] > left["value"] else "left"
        peak = max(left, right, key=lambda x: x["value"])
        parts.append(f"peak wheel torque {peak['value']:.2f} N m ({side}, t = {peak['t_s']:.2f} s)")
        parts.append(f"peak friction demand {s['peak_friction_demand_n']['value']:.1f} N")
        use = s["peak_traction_use"]["value"]  # null in the JSON when a contact lost its load
        finite = use is not None and math.isfinite(use)
        parts.append(f"peak traction use {use:.2f} (friction over mu N)" if finite
                     else "peak traction use unbounded (a contact lost its load)")
    parts.append(f"max path error {s['max_path_error_m']:.3f} m")
    return "; ".join(parts)


# The paper's section 8.1 figures and where ours come from.
PAPER_81 = [
    ("peak wheel torque, uncompensated [N m]", 12.38, "reversal_uncompensated",
     lambda s: s["peak_wheel_torque_nm"]),
    ("peak wheel torque, compensated [N m]", 5.22, "reversal_compensated",
     lambda s: s["peak_wheel_torque_nm"]),
    ("peak friction demand, uncompensated [N]", 225.1, "reversal_uncompensated",
     lambda s: s["peak_friction_demand_n"]["value"]),
    ("friction demand, compensated [N] (acceleration alone)", 94.5, "reversal_compensated",
     lambda s: s["peak_friction_demand_n"]["value"]),
]


def paper_table(summaries: dict) -> list:
    """Prints the paper's section 8.1 figures beside ours; returns them as rows."""
    print("\nPaper section 8.1 against this build (inverse dynamics, otbot1):")
    print(f"  {'figure':<56}{'paper':>9}{'ours':>9}{'diff':>8}")
    rows = []
    for label, paper, scenario, get in PAPER_81:
        s = summaries.get(scenario)
        if s is None or "peak_wheel_torque_nm" not in s:
            continue
        ours = get(s)
        print(f"  {label:<56}{paper:>9.2f}{ours:>9.2f}{100 * (ours - paper) / paper:>+7.1f}%")
        rows.append({"figure": label, "paper": paper, "ours": ours, "scenario": scenario})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oddrive", required=True)
    ap.add_argument("--scenarios", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = Path(args.out).resolve()  # the caller's, relative to this process's directory
    files = sorted(Path(args.scenarios).resolve().glob("*.yaml"))
    if not files:
        print(f"demo: no scenarios in {args.scenarios}", file=sys.stderr)
        return 1
    rows = []
    for i, f in enumerate(files, 1):
        run = out / f.stem
        print(f"[{i}/{len(files)}] {f.stem} ...", flush=True)
        r = subprocess.run([str(Path(args.oddrive).resolve()), "simulate", str(f), "--out", str(run),
                            "--quiet"], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            print(f"demo: oddrive simulate {f} failed (exit {r.returncode})", file=sys.stderr)
            return r.returncode
        p = subprocess.run([sys.executable, str(HERE / "plot_run.py"), str(run)],
                           capture_output=True, text=True)
        if p.returncode != 0:
            print(p.stderr, file=sys.stderr)
            print(f"demo: plotting {run} failed (exit {p.returncode})", file=sys.stderr)
            return p.returncode
        rows.append((f.stem, json.loads((run / "summary.json").read_text()), run))

    width = 100
    print()
    print("=" * width)
    print("offset_diff_drive demo: the paper's scenarios, each with its model".center(width))
    print("=" * width)
    for name, s, run in rows:
        print(f"\n{name}  ({s['model']} model, {s['params']}, {s['steps']} rows, "
              f"commands every {s['dt_s'] * 1e3:.0f} ms)")
        for label, text in (("measured", headline(s)), ("paper", s["paper_reports"])):
            lines = textwrap.wrap(text, width - 14)
            print(f"  {label:<10}  {lines[0]}")
            for line in lines[1:]:
                print(f"  {'':<10}  {line}")
        print(f"  {'files':<10}  {run}/{{trajectory.csv,summary.json,path.png,angles.png,velocities.png}}")
    summaries = {name: s for name, s, _ in rows}
    table = paper_table(summaries)
    with open(out / "summary.json", "w") as f:
        json.dump({"scenarios": summaries, "paper_section_8_1": table}, f, indent=2)
    if "reversal_uncompensated" in summaries and "reversal_compensated" in summaries:
        page = out / "reversal_dynamics.png"
        r = subprocess.run([sys.executable, str(HERE / "plot_dynamics.py"),
                            str(out / "reversal_uncompensated"), str(out / "reversal_compensated"),
                            str(page)], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            print(f"demo: plotting {page} failed (exit {r.returncode})", file=sys.stderr)
            return r.returncode
        print(f"  torques and friction demand like Figs. 14-16: {page}")
    print(f"demo: {len(rows)} scenarios in {out}, summaries in {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
