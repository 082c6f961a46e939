#!/usr/bin/python3
"""Plots one oddrive run like the paper's figures.

usage: scripts/plot_run.py RUN_DIR

Reads RUN_DIR/trajectory.csv, reference.csv and summary.json and writes
  RUN_DIR/path.png        path of p with chassis outlines at even instants (Figs. 6, 7, 10)
  RUN_DIR/angles.png      theta_c, gamma and gamma_goal over time, pull/push shading (Fig. 18)
  RUN_DIR/velocities.png  commanded and executed velocities, wheel speeds
"""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run: Path):
    traj = np.genfromtxt(run / "trajectory.csv", delimiter=",", names=True)
    ref = np.genfromtxt(run / "reference.csv", delimiter=",", names=True)
    summary = json.loads((run / "summary.json").read_text())
    return traj, ref, summary


def unit(a):
    return np.array([np.cos(a), np.sin(a)])


def draw_robot(ax, row, g, alpha):
    """Chassis (axle, wheels, arm to p and the caster) for one trajectory row."""
    p = np.array([row["x"], row["y"]])
    tc, beta = row["theta_c"], row["beta"]
    e1, e2 = unit(tc), unit(tc + np.pi / 2)
    w = p - g["d1"] * e1
    wl, wr = w + g["d2"] / 2 * e2, w - g["d2"] / 2 * e2
    c = p + g["d4"] * e1
    f = unit(tc + beta - np.pi / 2)
    k = c + g["d3"] * f
    kw = dict(alpha=alpha, solid_capstyle="butt")
    ax.plot(*np.c_[wl, wr], color="0.3", lw=1.0, **kw)                      # axle
    ax.plot(*np.c_[w, c], color="0.3", lw=1.0, **kw)                        # chassis arm
    for centre in (wl, wr):                                                 # drive wheels
        ax.plot(*np.c_[centre - g["R"] * e1, centre + g["R"] * e1], color="tab:red", lw=3, **kw)
    ax.plot(*np.c_[c, k], color="tab:purple", lw=1.0, **kw)                 # caster fork
    ax.plot(*np.c_[k - g["Rc"] * f, k + g["Rc"] * f], color="tab:purple", lw=2, **kw)
    ax.plot(*p, "o", color="tab:blue", ms=3, alpha=alpha)


def plot_path(run, traj, ref, s, outlines=12):
    fig, ax = plt.subplots(figsize=(8, 6.5))
    ax.plot(ref["x"], ref["y"], "--", color="tab:green", lw=1.2, label="intended path")
    ax.plot(traj["x"], traj["y"], color="tab:blue", lw=1.2, label="path of p")
    idx = np.linspace(0, len(traj) - 1, outlines).astype(int)
    for i in idx:
        draw_robot(ax, traj[i], s["geometry_m"], 0.75)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{s['scenario']}: chassis at {outlines} even instants")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    fig.savefig(run / "path.png", dpi=110)
    plt.close(fig)


def shade_regions(ax, t, region):
    """Red where the velocity is in pull, green in push."""
    for code, colour in ((-1, "tab:red"), (1, "tab:green")):
        mask = region == code
        ax.fill_between(t, 0, 1, where=mask, color=colour, alpha=0.08,
                        transform=ax.get_xaxis_transform(), step="post", lw=0)


def plot_angles(run, traj, s):
    t = traj["t"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    a1.plot(t, np.degrees(traj["theta_c"]), color="tab:blue")
    a1.set_ylabel(r"$\theta_c$ [deg]")
    a1.set_title(f"{s['scenario']}: chassis heading and velocity angle (red: pull, green: push)")
    moving = traj["moving"] > 0
    gamma = np.where(moving, np.degrees(np.mod(traj["gamma"], 2 * np.pi)), np.nan)
    goal = np.where(moving, np.degrees(np.mod(traj["gamma_goal"], 2 * np.pi)), np.nan)
    a2.plot(t, gamma, color="tab:blue", label=r"$\gamma$")
    a2.plot(t, goal, "--", color="tab:orange", label=r"$\gamma_{goal}$")
    a2.axhline(90, color="0.5", lw=0.6)
    a2.axhline(270, color="0.5", lw=0.6)
    a2.set_ylim(-5, 365)
    a2.set_yticks([0, 90, 180, 270, 360])
    a2.set_ylabel(r"$\gamma$ in [0, 360) [deg]")
    a2.set_xlabel("t [s]")
    a2.legend(loc="best")
    for ax in (a1, a2):
        shade_regions(ax, t, traj["region"])
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(run / "angles.png", dpi=110)
    plt.close(fig)


def plot_velocities(run, traj, s):
    t = traj["t"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    a1.plot(t, traj["cmd_vx"], "--", color="tab:blue", label=r"command $v_x$")
    a1.plot(t, traj["cmd_vy"], "--", color="tab:orange", label=r"command $v_y$")
    a1.plot(t, traj["vx"], color="tab:blue", lw=0.9, label=r"executed $v_x$")
    a1.plot(t, traj["vy"], color="tab:orange", lw=0.9, label=r"executed $v_y$")
    a1.set_ylabel("velocity of p [m/s]")
    a1.set_title(f"{s['scenario']}: velocities (command before compensation, executed after)")
    a1.legend(loc="best", ncol=2)
    a2.plot(t, traj["d_alpha_l"], label=r"$\dot\alpha_L$")
    a2.plot(t, traj["d_alpha_r"], label=r"$\dot\alpha_R$")
    a2.plot(t, traj["d_phi"], label=r"$\dot\varphi$")
    a2.set_ylabel("axis rates [rad/s]")
    a2.set_xlabel("t [s]")
    a2.legend(loc="best", ncol=3)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(run / "velocities.png", dpi=110)
    plt.close(fig)


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    run = Path(sys.argv[1])
    for name in ("trajectory.csv", "reference.csv", "summary.json"):
        if not (run / name).is_file():
            print(f"plot_run: {run / name} not found (run oddrive simulate first)", file=sys.stderr)
            return 1
    traj, ref, s = load(run)
    plot_path(run, traj, ref, s)
    plot_angles(run, traj, s)
    plot_velocities(run, traj, s)
    print(f"plot_run: wrote {run}/{{path,angles,velocities}}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
