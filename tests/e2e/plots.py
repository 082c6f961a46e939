"""One figure per closed-loop run, from its bag: the path by ground truth and by odometry, the
chassis heading by ground truth with the region shaded, the speed, and the run's own panel
(the wheel torques of the PLC's feedback beside the inverse model's, for the reversal)."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def run_plot(bag, t0, T, name, out_dir, extra):
    cs, gt, od = bag.cs, bag.gt, bag.odom
    rows = 3 if "torque" in extra else 2
    fig, ax = plt.subplots(rows, 2, figsize=(12, 3.4 * rows))
    ax = ax.ravel()
    a = ax[0]
    a.plot(gt["x"], gt["y"], "k-", lw=1.5, label="ground truth")
    a.plot(od["x"], od["y"], "C1--", lw=1, label="odometry (drive_node)")
    for _, pts in bag.plans()[-1:]:
        a.plot(pts[:, 0], pts[:, 1], "C2:", lw=1, label="planned path")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.legend(fontsize=8)
    a.set_title(f"{name}: path")
    t = cs["t"] - t0
    a = ax[1]
    a.plot(t, np.degrees(cs["theta_c_true"]), "k-", lw=1)
    pull = cs["region_measured"] == -1
    a.fill_between(t, 0, 1, where=pull, color="C3", alpha=0.15, transform=a.get_xaxis_transform(),
                   label="pull (measured)")
    a.set_xlabel("t [s]")
    a.set_ylabel("theta_c [deg]")
    a.legend(fontsize=8)
    a.set_title("chassis heading (ground truth)")
    a = ax[2]
    a.plot(gt["t"] - t0, np.hypot(gt["vx"], gt["vy"]), "k-", lw=1, label="ground truth")
    a.plot(t, cs["speed_measured"], "C1--", lw=1, label="odometry")
    a.set_xlabel("t [s]")
    a.set_ylabel("speed [m/s]")
    a.legend(fontsize=8)
    a = ax[3]
    ct = bag.contacts
    if len(ct["t"]):
        a.plot(ct["t"] - t0, ct["traction_use"], "C0-", lw=1)
    a.axhline(1.0, color="C3", lw=0.8)
    a.set_xlabel("t [s]")
    a.set_ylabel("traction use, largest wheel")
    if "torque" in extra:
        t_fb, tau, t_m, tau_m = extra["torque"]
        for i, side in enumerate(("left", "right")):
            a = ax[4 + i]
            a.plot(t_fb, tau[:, i], "k-", lw=1, label="PLC feedback (physics_node)")
            a.plot(t_m, tau_m[:, i], "C3--", lw=1, label="inverse model (oddrive)")
            a.set_xlabel("t [s]")
            a.set_ylabel(f"{side} wheel torque [N m]")
            a.legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, f"{name}.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
