#!/usr/bin/python3
"""Wheel torques and friction demand of two dynamic runs on one page (paper Figs. 14-16).

usage: scripts/plot_dynamics.py UNCOMPENSATED_DIR COMPENSATED_DIR OUT.png

Each folder is an `oddrive simulate --model inverse|forward` run. The page has the wheel
torques of both (Fig. 14), their friction demand against the paper's 94.5 N (Fig. 15), and the
compensated torques during the acceleration phase (Fig. 16).
"""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PAPER = {"peak_uncompensated": 12.38, "peak_compensated": 5.22, "friction_uncompensated": 225.1,
         "friction_acceleration": 94.5}


def load(run: Path):
    traj = np.genfromtxt(run / "trajectory.csv", delimiter=",", names=True)
    summary = json.loads((run / "summary.json").read_text())
    if "tau_l" not in traj.dtype.names:
        sys.exit(f"plot_dynamics: {run} is a kinematic run; use --model inverse or forward")
    return traj, summary


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    (tu, su), (tc, sc) = load(Path(sys.argv[1])), load(Path(sys.argv[2]))
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for ax, traj, s, peak in ((axes[0, 0], tu, su, PAPER["peak_uncompensated"]),
                              (axes[0, 1], tc, sc, PAPER["peak_compensated"])):
        ax.plot(traj["t"], traj["tau_l"], label=r"$\tau_{u,\alpha_L}$")
        ax.plot(traj["t"], traj["tau_r"], label=r"$\tau_{u,\alpha_R}$")
        ours = s["peak_wheel_torque_nm"]
        ax.axhline(peak, color="0.4", ls=":", lw=1, label=f"paper peak {peak} N m")
        ax.axhline(-peak, color="0.4", ls=":", lw=1)
        ax.set_title(f"{s['scenario']} ({s['model']}): peak {ours:.2f} N m")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("wheel torque [N m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best")
    ax = axes[1, 0]
    ax.plot(tu["t"], tu["friction_demand"], label=f"{su['scenario']}")
    ax.plot(tc["t"], tc["friction_demand"], label=f"{sc['scenario']}")
    ax.axhline(PAPER["friction_uncompensated"], color="tab:blue", ls=":", lw=1,
               label=f"paper peak {PAPER['friction_uncompensated']} N")
    ax.axhline(PAPER["friction_acceleration"], color="tab:orange", ls=":", lw=1,
               label=f"paper, acceleration alone {PAPER['friction_acceleration']} N")
    ax.set_title("friction demand |F_L| + |F_R| + |F_caster| (Fig. 15)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[N]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax = axes[1, 1]
    accel = tc["t"] <= tc["t"][-1] / 4 + 0.1
    ax.plot(tc["t"][accel], tc["tau_l"][accel], label=r"$\tau_{u,\alpha_L}$")
    ax.plot(tc["t"][accel], tc["tau_r"][accel], label=r"$\tau_{u,\alpha_R}$")
    ax2 = ax.twinx()
    ax2.plot(tc["t"][accel], np.degrees(tc["beta"][accel]), color="tab:purple", lw=0.8,
             label=r"caster $\beta$")
    ax2.set_ylabel(r"$\beta$ [deg]", color="tab:purple")
    ax.set_title("compensated, acceleration phase: the caster's effect (Fig. 16)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel torque [N m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(sys.argv[3], dpi=100)
    print(f"plot_dynamics: wrote {sys.argv[3]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
