"""The paper's experiments closed loop: each runs the real stack (stack.Stack), drives it as an
operator or a planner user would (live.Live), and is judged from its bag and LCM log.

One source for each experiment: its scenario file in config/scenarios. The scenario runner
(`oddrive simulate`) gives the operator's command (the trajectory's cmd_* columns: the input
before compensation, hits included) and the kinematic or dynamic figures it is compared with;
`oddrive nodes` turns the scenario's initial state and compensation into physics_node's and
drive_node's parameters, `oddrive path` its path into the poses a user sends. The closed loop's
heading figures are the runner's own: its bag becomes a trajectory in the runner's columns and
`oddrive summarize` reports it as it reports a run of the runner. No formula of the core is
computed again here.
"""
import csv
import json
import math
import os
import re
import subprocess
import time

import numpy as np
import yaml

import lcmlog
from bagdata import BagData, polyline_distance
from stack import SOURCE, Stack

SCENARIOS = os.path.join(SOURCE, "config", "scenarios")
DEG = math.pi / 180.0


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


class Check:
    """One claim of a run, with the figure it rests on: the harness fails if any is false."""

    def __init__(self, name, ok, detail):
        self.name, self.ok, self.detail = name, bool(ok), detail

    def as_dict(self):
        return {"name": self.name, "ok": self.ok, "detail": self.detail}


class Scenario:
    """A scenario file and the scenario runner's run of it."""

    def __init__(self, name, oddrive, out_dir, model=None, variant=None, tag="runner",
                 args=()):
        """variant: keys replacing the file's (the run is then of a copy in out_dir); args: more
        of `oddrive simulate`'s flags."""
        self.name, self.oddrive = name, oddrive
        self.path = os.path.join(SCENARIOS, f"{name}.yaml")
        with open(self.path) as f:
            self.spec = yaml.safe_load(f)
        if variant:
            self.spec.update(variant)
            self.spec["params"] = os.path.join(SOURCE, "config", "params",
                                               f"{self.spec['params']}.yaml")
            self.path = os.path.join(out_dir, f"{name}.{tag}.yaml")
            with open(self.path, "w") as f:
                yaml.safe_dump(self.spec, f)
            self.spec["params"] = os.path.splitext(os.path.basename(self.spec["params"]))[0]
        self.dir = os.path.join(out_dir, f"{name}.{tag}")
        argv = [oddrive, "simulate", self.path, "-o", self.dir, "-q"]
        if model:
            argv += ["--model", model]
        subprocess.run(argv + list(args), check=True)
        with open(os.path.join(self.dir, "summary.json")) as f:
            self.summary = json.load(f)
        with open(os.path.join(self.dir, "trajectory.csv")) as f:
            rows = list(csv.DictReader(f))
        self.traj = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
        ref = os.path.join(self.dir, "reference.csv")
        self.reference = None
        if os.path.exists(ref):
            a = np.loadtxt(ref, delimiter=",", skiprows=1, ndmin=2)
            self.reference = a if len(a) >= 2 else None

    @property
    def duration(self):
        return float(self.traj["t"][-1])

    def command(self, t):
        """The operator's command at t (odom frame): the runner's input of the step holding t."""
        tt = self.traj["t"]
        i = min(max(int(np.searchsorted(tt, t, side="right")) - 1, 0), len(tt) - 1)
        return (self.traj["cmd_vx"][i], self.traj["cmd_vy"][i], self.traj["cmd_wp"][i])

    def node_parameters(self):
        """{physics_node: {...}, drive_node: {...}}: what starts the nodes as the runner starts
        (`oddrive nodes`)."""
        out = subprocess.run([self.oddrive, "nodes", self.path], check=True,
                             capture_output=True, text=True).stdout
        return yaml.safe_load(out)

    def physics_overrides(self):
        return dict(self.node_parameters()["physics_node"])

    def drive_overrides(self):
        return dict(self.node_parameters()["drive_node"])

    def poses(self):
        """The junction poses (x, y, heading) of the scenario's path (`oddrive path`)."""
        out = subprocess.run([self.oddrive, "path", self.path], check=True,
                             capture_output=True, text=True).stdout
        return [tuple(float(v) for v in line.split(",")) for line in out.split()[1:]]

    def summarize(self, name, out_dir, t, columns):
        """`oddrive summarize` of a trajectory in the runner's columns: t [s] (scenario time) and
        columns {name: array}; the summary's JSON as a dict."""
        csv_path = os.path.join(out_dir, f"{name}.trajectory.csv")
        names = ["t"] + list(columns)
        with open(csv_path, "w") as f:
            f.write(",".join(names) + "\n")
            for row in zip(t, *columns.values()):
                f.write(",".join(repr(float(v)) for v in row) + "\n")
        out = subprocess.run([self.oddrive, "summarize", csv_path, "--scenario", self.path],
                             check=True, capture_output=True, text=True).stdout
        return json.loads(out)


# Faster than this the measured direction of motion (gamma, the region) is the robot's, not the
# encoders' noise at a start or a stop [m/s].
MOVING_SPEED = 0.1


def closed_loop_summary(scn, ctx, name, bag, t0, T, shift=0.0, heading="truth"):
    """The closed loop's run summarized as the runner summarizes its own: ground truth's pose,
    the chassis heading by ground truth (or by odometry: heading="odometry"), the caster, and
    the measured direction and region, over the command's span [t0, t0 + T] (wall clock);
    shift [s] moves the scenario's clock (a blow sent late by that much)."""
    cs = bag.cs
    sel = (cs["t"] >= t0) & (cs["t"] <= t0 + T)
    t = cs["t"][sel]
    gt = bag.gt
    cols = {"x": np.interp(t, gt["t"], gt["x"]), "y": np.interp(t, gt["t"], gt["y"]),
            "theta_p": np.interp(t, gt["t"], np.unwrap(gt["theta_p"])),
            "theta_c": (cs["theta_c_true"] if heading == "truth"
                        else np.unwrap(cs["theta_c"]))[sel],
            "beta": cs["beta"][sel], "gamma": cs["gamma_measured"][sel],
            "gamma_goal": cs["gamma_goal"][sel], "region": cs["region_measured"][sel],
            "moving": (cs["speed_measured"][sel] > MOVING_SPEED).astype(float)}
    return scn.summarize(f"{name}.{heading}", ctx.out, t - t0 - shift, cols)


def run_stack(ctx, name, stack, body):
    """Starts stack, waits until it is up, runs body(), stops the stack (also when body fails)
    and returns what body returned."""
    print(f"{name}: starting the stack", flush=True)
    ctx.live.forget()
    stack.start()
    try:
        ctx.live.wait_ready()
        time.sleep(1.0)  # the bag and the LCM log are recording
        return body()
    finally:
        stack.stop()


def progress_line(ctx, name, total):
    def line(t):
        if int(t) % 10 == 0:
            cs = ctx.live.fresh("chassis")
            extra = ""
            if cs is not None:
                extra = (f", theta_c {math.degrees(cs.theta_c):.1f} deg, speed "
                         f"{cs.speed_measured:.2f} m/s, bridge state {cs.bridge_state}")
            print(f"  {name}: {t:.0f} of {total:.0f} s{extra}", flush=True)
    return line


def drive_scenario(ctx, name, scn, extra=None):
    """Plays the scenario's command into cmd_vel at 250 Hz, then 2 s of zero; extra(t) is called
    every period (the impact's service call). Returns the wall time of the command's start."""
    def velocity(t):
        if extra:
            extra(t)
        return scn.command(t)
    t0 = ctx.live.drive(velocity, scn.duration, progress=progress_line(ctx, name, scn.duration))
    ctx.live.hold_zero(2.0)
    return time.time() - (time.monotonic() - t0)


def simulation_stalls(log, threshold_ms=5.0, window=25):
    """When physics_node fell behind the wall clock and skipped steps (a stall of this VM): its
    step count (the feedback's plc_cycle, one per `step` of config/physics.yaml) against the
    bridge's receive times loses more than threshold_ms, judged on the medians of `window`
    replies either side, so that one late reply is not a stall. [(bridge CLOCK_MONOTONIC [s],
    wall clock [s], ms lost)]."""
    with open(os.path.join(SOURCE, "config", "physics.yaml")) as f:
        step_ms = 1e3 * yaml.safe_load(f)["step"]
    fb = log["ODD_AXIS_FEEDBACK"]
    if len(fb) < 2 * window:
        return []
    mono = np.array([m["monotonic_ns"] for _, m in fb]) * 1e-6
    cycles = np.array([m["plc_cycle"] for _, m in fb], dtype=float)
    lag = (mono - mono[0]) - (cycles - cycles[0]) * step_ms
    stalls, i = [], window
    while i < len(fb) - window:
        lost = np.median(lag[i:i + window]) - np.median(lag[i - window:i])
        if lost > threshold_ms:
            k = i - window + int(np.argmax(np.diff(lag[i - window:i + window]))) + 1
            stalls.append((mono[k] * 1e-3, fb[k][1]["utime"] * 1e-6, float(lost)))
            i = k + window
        else:
            i += 1
    return stalls


def feedback_torques(log, t0, duration, exclude=()):
    """Wheel torques of the PLC's feedback (scenario time, left, right) from the LCM log, and
    how many samples were left out: those in an exclude interval (bridge CLOCK_MONOTONIC [s])."""
    fb = log["ODD_AXIS_FEEDBACK"]
    t = np.array([m["utime"] * 1e-6 for _, m in fb]) - t0
    mono = np.array([m["monotonic_ns"] * 1e-9 for _, m in fb])
    tau = np.array([m["torque"][:2] for _, m in fb])
    sel = (t >= 0) & (t <= duration)
    kept = sel.copy()
    for a, b in exclude:
        kept &= (mono < a) | (mono > b)
    return t[kept], tau[kept], int(np.sum(sel & ~kept))


def physics_summary(stack):
    """physics_node's closing line (pacing: lateness, overruns, steps skipped), or None."""
    m = re.search(r"physics_node: stopped after .*", stack.log_text("sim"))
    return m.group(0) if m else None


def link_summary(log, t0=None, t1=None):
    """The link's rates and the bridge's counters; its states between t0 and t1 (wall clock;
    the whole log by default: the stop at the end of a run is STOPPING)."""
    st = [m for t, m in log["ODD_BRIDGE_STATUS"]
          if (t0 is None or t >= t0) and (t1 is None or t <= t1)]
    rates = lcmlog.rates(log)
    last = st[-1] if st else {}
    return {"rates_hz": {c: round(r, 2) for c, r in rates.items()},
            "bridge_states": sorted({m["state"] for m in st}),
            "feedback_sequence_gaps": last.get("feedback_sequence_gaps"),
            "feedback_missed_periods": last.get("feedback_missed_periods"),
            "feedback_bad_crc": last.get("feedback_bad_crc"),
            "deadline_misses": last.get("deadline_misses"),
            "lateness_p99_us": last.get("lateness_total_us", [None] * 5)[2]}


def lcm_log_check(log, bag):
    """lcm-logger's log read back: the three channels at their rates. The bridge's feedback
    comes once per 4 ms period, its status once a second and on each state change; drive_node
    sends a command per feedback, one more at once on each new cmd_vel (README), and steps by
    itself every period while the feedback is more than 1.5 periods late (a stall of this VM
    holding physics_node up): the commands are the feedback, the cmd_vel messages and those
    own steps of the same span."""
    with open(os.path.join(SOURCE, "config", "drive.yaml")) as f:
        period = yaml.safe_load(f)["period"]
    rates = lcmlog.rates(log)
    cmd = log["ODD_AXIS_COMMAND"]
    t0, t1 = cmd[0][0], cmd[-1][0]
    fb = np.array([t for t, _ in log["ODD_AXIS_FEEDBACK"] if t0 <= t <= t1])
    gaps = np.diff(fb)
    late = gaps[gaps > 1.5 * period]
    own = int(np.sum(np.floor((late - 1.5 * period) / period) + 1))
    n_vel = sum(1 for c in bag.cmd_vel if t0 <= c[0] <= t1)
    expected = len(fb) + n_vel + own
    ok = (abs(rates["ODD_AXIS_FEEDBACK"] / 250.0 - 1) < 0.03
          and abs(len(cmd) / expected - 1) < 0.03
          and 0.9 <= rates["ODD_BRIDGE_STATUS"] < 3.0)
    return Check("the LCM log holds the three channels at their rates", ok,
                 ", ".join(f"{c} {r:.2f} Hz" for c, r in rates.items())
                 + f"; {len(cmd)} commands for {len(fb)} feedback + {n_vel} cmd_vel + {own} own "
                 f"steps in {len(late)} feedback gaps (bounds: feedback 250 Hz +-3 %, commands "
                 "= their sum +-3 %, status 0.9-3 Hz)")


# --------------------------------------------------------------------------------------------
# Reversal (paper 7.1), with and without compensation.

def play_scenario(ctx, name, run=None, drive=None):
    """The scenario's command closed loop from its initial state, with its compensation (and
    drive_node's parameters `drive` besides), recorded as run (default: name): (scenario, stack,
    t0 [wall clock of the command's start], bag, LCM log)."""
    scn = Scenario(name, ctx.oddrive, ctx.out)
    nodes = scn.node_parameters()
    stack = Stack(run or name, ctx.out, params=scn.spec["params"],
                  physics=dict(nodes["physics_node"]),
                  drive=dict(nodes["drive_node"], **(drive or {})),
                  params_set=nodes.get("parameter_set"))
    t0 = run_stack(ctx, name, stack, lambda: drive_scenario(ctx, name, scn))
    return scn, stack, t0, BagData(stack.bag), lcmlog.read(stack.lcm_log)


def reversal(ctx, compensated, dynamic=False):
    """The reversal; dynamic: with drive_node's dynamic limiter on (its figures beside those of
    the run without, when that ran before in the same folder)."""
    name = "reversal_compensated" if compensated else "reversal_uncompensated"
    run = name + ("_dynamic" if dynamic else "")
    # Dynamic: the limiter with the loops' response (the uncompensated reversal's end needs it
    # to keep its wheels rolling, docs/model.md#the-dynamic-limiter).
    scn, stack, t0, bag, log = play_scenario(
        ctx, name, run,
        {"dynamic_limits": True, "dynamic_loop_response": True} if dynamic else None)
    name = run
    cs = bag.cs
    T = scn.duration
    ours = closed_loop_summary(scn, ctx, name, bag, t0, T)
    left, th_end = ours["t_left_pull_s"], ours["theta_c_final_deg"]
    gam = ours["max_abs_gamma_err_deg"]  # from pure pull: the reversal's gamma_goal is pi
    # A VM stall that makes physics_node skip steps leaves the drives' PI loops behind the
    # command, and their catch-up is a torque of the stall, not of the experiment: the torques
    # are judged without the 0.3 s after each (figures and check say how many samples).
    stalls = simulation_stalls(log)
    after_stalls = [(a - 0.02, a + 0.3) for a, _, _ in stalls]
    t_fb, tau, excluded = feedback_torques(log, t0, T, after_stalls)
    peak_fb = float(np.max(np.abs(tau)))
    tr = scn.traj
    tau_model = np.abs(np.concatenate([tr["tau_l"], tr["tau_r"]]))
    peak_model = float(np.max(tau_model))
    # The checks compare p99s, which a single spike cannot move.
    p99_fb = float(np.percentile(np.abs(tau), 99))
    p99_model = float(np.percentile(tau_model, 99))
    # The model's torques at the feedback's instants, for a time series comparison.
    model_at = np.stack([np.interp(t_fb, tr["t"], tr["tau_l"]),
                         np.interp(t_fb, tr["t"], tr["tau_r"])], axis=1)
    rms = float(np.sqrt(np.mean((tau - model_at) ** 2)))
    twist = odometry_twist_error(bag, t0 + T / 4 + 0.3, t0 + 3 * T / 4 - 0.3)
    t_end = t0 + T + 1.0  # at rest again
    truth, odo = bag.truth_at(t_end), bag.odom_at(t_end)
    odom_off = float(math.hypot(truth[0] - odo[0], truth[1] - odo[1]))
    ct = bag.contacts
    during = (ct["t"] >= t0) & (ct["t"] <= t0 + T)
    s = scn.summary
    fig = {"t_left_pull_s": left, "runner_t_left_pull_s": s.get("t_left_pull_s"),
           "theta_c_final_deg": th_end, "runner_theta_c_final_deg": s.get("theta_c_final_deg"),
           "max_abs_gamma_err_deg": gam,
           "runner_max_abs_gamma_err_deg": s.get("max_abs_gamma_err_deg"),
           "peak_wheel_torque_feedback_nm": peak_fb, "peak_wheel_torque_inverse_model_nm":
           peak_model, "paper_peak_wheel_torque_nm": 5.22 if compensated else 12.38,
           "p99_wheel_torque_feedback_nm": p99_fb, "p99_wheel_torque_inverse_model_nm":
           p99_model, "wheel_torque_rms_difference_nm": rms,
           "physics_node_summary": physics_summary(stack),
           "simulation_stalls": [{"t_s": w - t0, "ms_lost": ms} for _, w, ms in stalls],
           "torque_samples_excluded": excluded,
           "odometry_twist_vs_ground_truth": twist,
           "odometry_off_ground_truth_at_the_end_m": odom_off,
           "peak_traction_use_ground_truth": float(np.max(ct["traction_use"][during])),
           "lifted_samples": int(np.sum(ct["lifted"][during] > 0)),
           "distance_travelled_m": bag.distance_travelled(t0, t0 + T),
           "dynamic_limiter": dynamic_summary(bag, t0, T, stack),
           "link": link_summary(log, t0, t0 + T)}
    checks = []
    if compensated:
        # Issue 16: the twist was one feedback interval's position difference (spikes of 374
        # mm/s at 1.2 m/s); the mean over velocity_rolling_window_size intervals, on the state's
        # own clock, holds it within 1 % + 5 mm/s at p99 and 3 % at the worst.
        v = twist["speed_m_per_s"]
        checks.append(Check("the odometry's twist matches the ground truth at steady speed",
                            twist["p99_mm_per_s"] <= 10 * v + 5 and twist["max_mm_per_s"] <= 30 * v,
                            f"speed error at {v:.2f} m/s over {twist['samples']} samples: p50 "
                            f"{twist['p50_mm_per_s']:.1f}, p99 {twist['p99_mm_per_s']:.1f}, max "
                            f"{twist['max_mm_per_s']:.1f} mm/s (bounds {10 * v + 5:.0f} and "
                            f"{30 * v:.0f})"))
        checks.append(Check("stays in pull", ours["pull_throughout"] and gam < 10.0,
                            f"pull throughout: {ours['pull_throughout']} (from "
                            f"{ours['t_first_pull_s']} s), gamma at most {gam:.2f} deg from "
                            "pure pull (bound 10)"))
        checks.append(Check("wheel torques near the inverse model's",
                            abs(p99_fb - p99_model) < 0.25 * p99_model
                            and excluded < 0.2 * (len(t_fb) + excluded),
                            f"p99 of the feedback's {p99_fb:.2f} N m, of the inverse model's "
                            f"{p99_model:.2f} N m (bound 25 %); peaks {peak_fb:.2f} and "
                            f"{peak_model:.2f} N m; {excluded} samples after {len(stalls)} "
                            "simulation stalls left out (at most 20 %)"))
        if dynamic:
            # Issue 17: the paper's compensated reversal keeps the bounds (the prediction of the
            # run without the limiter never crosses one), so the limiter must leave it alone.
            checks.append(limiter_idle_check(fig["dynamic_limiter"]))
    elif dynamic:
        # Issue 17: without the limiter the flip slides the left wheel (traction use 1.7) and
        # the odometry ends about 0.33 m off. With it, drive_node's own prediction must keep the
        # bounds wherever it does not slow down, and the odometry end within the 5 cm
        # of the truth (2-3 mm with the look-ahead, 2.8-3.2 cm without, docs/e2e.md).
        d = fig["dynamic_limiter"]
        # The runner with the same limiter and drive_node's parameters of this run: the paper's
        # motion itself keeps the bounds (it needs 12.6 N m), so what the limiter meets here is
        # the drive's tracking.
        limited = Scenario(name.replace("_dynamic", ""), ctx.oddrive, ctx.out, tag="limited",
                           args=["--dynamic-limits", "--drive", stack.drive_cfg]).summary
        fig["runner_with_the_limiter"] = {
            "rate_limited_steps": limited["rate_limited_steps"],
            "peak_wheel_torque_nm": limited["peak_wheel_torque_nm"],
            "peak_traction_use": limited["peak_traction_use"]["value"]}
        bounds = dynamic_bounds(scn.spec["params"])
        cs = bag.cs
        sel = (cs["t"] >= t0) & (cs["t"] <= t0 + T) & (cs["dynamic_slowing"] == 0)
        tq = np.max(np.abs(np.concatenate([cs["torque_left"][sel], cs["torque_right"][sel]])))
        tu = float(np.max(cs["traction_use_predicted"][sel]))
        checks.append(Check("the dynamic limiter acts and its prediction keeps the bounds",
                            sum(d["limited_samples"].values()) > 0
                            and tq <= bounds["wheel_torque_nm"] * 1.001
                            and tu <= bounds["traction_use"] * 1.001,
                            f"limited in {d['limited_samples']} of {d['samples']} chassis_state "
                            f"samples, slowing down in {d['slowing_samples']}; elsewhere the "
                            f"predicted wheel torque at most {tq:.2f} N m (bound "
                            f"{bounds['wheel_torque_nm']:.1f}) and traction use {tu:.3f} (bound "
                            f"{bounds['traction_use']})"))
        checks.append(Check("the wheels' torques stay within the torque bound (feedback)",
                            peak_fb <= bounds["wheel_torque_nm"],
                            f"peak {peak_fb:.1f} N m, p99 {p99_fb:.1f} N m (bound "
                            f"{bounds['wheel_torque_nm']:.1f}: dynamic_torque_fraction of the "
                            f"motors' limit; {excluded} samples after simulation stalls left out)"))
        checks.append(Check("the odometry ends within 5 cm of the truth",
                            odom_off <= 0.05,
                            f"{odom_off * 1000:.0f} mm from ground truth at rest (bound 50; "
                            f"without the limiter about 330); the ground truth's traction use "
                            f"up to {fig['peak_traction_use_ground_truth']:.2f}, the feedback's "
                            f"wheel torque p99 {p99_fb:.1f} N m"))
        # The wheels roll (issue 17): the look-ahead slows the swing down before it, the loops'
        # response to each step keeps the reversal's end within the bound (0.78-0.85 in three
        # runs; 1.67-1.69 with neither, 0.96-1.04 with the look-ahead alone, docs/e2e.md).
        checks.append(Check("the wheels roll: the ground truth's traction use stays below 1",
                            fig["peak_traction_use_ground_truth"] < 1.0,
                            f"peak {fig['peak_traction_use_ground_truth']:.2f} by ground truth "
                            f"(bound 1; the limiter keeps {bounds['traction_use']} in its "
                            f"prediction; without the limiter about 1.7); {len(stalls)} simulation "
                            "stalls"))
    else:
        checks.append(Check("switches to push", left is not None and abs(wrap_deg(th_end)) < 30,
                            f"left pull at {left} s (runner {s.get('t_left_pull_s')}), theta_c "
                            f"ends at {th_end:.1f} deg (push: within 30 of 0)"))
        checks.append(Check("wheel torques above the compensated run's", p99_fb > 8.0,
                            f"p99 of the feedback's {p99_fb:.2f} N m (peak {peak_fb:.2f}), "
                            f"inverse model's peak {peak_model:.2f} N m (the compensated "
                            "reversal needs about 5)"))
    checks.append(Check("the link stayed up", fig["link"]["bridge_states"] == [1],
                        f"bridge states {fig['link']['bridge_states']} (1: RUNNING)"))
    checks.append(lcm_log_check(log, bag))
    if dynamic:
        side_by_side(ctx, run.replace("_dynamic", ""), fig, "without_the_limiter", (
            "t_left_pull_s", "theta_c_final_deg", "max_abs_gamma_err_deg",
            "p99_wheel_torque_feedback_nm", "peak_wheel_torque_feedback_nm",
            "odometry_off_ground_truth_at_the_end_m", "peak_traction_use_ground_truth",
            "dynamic_limiter"))
    plots = {"torque": (t_fb, tau, tr["t"], np.stack([tr["tau_l"], tr["tau_r"]], axis=1))}
    return finish(ctx, name, stack, bag, t0, T, fig, checks, plots,
                  moments={"start": 0.3, "middle": T / 2, "end": T + 1.0})


def dynamic_bounds(params):
    """The dynamic limiter's bounds as drive_node has them: config/drive.yaml's dynamic_* keys,
    the torque's as a share of the parameter set's wheel_torque_max."""
    with open(os.path.join(SOURCE, "config", "drive.yaml")) as f:
        drive = yaml.safe_load(f)
    with open(os.path.join(SOURCE, "config", "params", f"{params}.yaml")) as f:
        robot = yaml.safe_load(f)
    return {"wheel_torque_nm": drive["dynamic_torque_fraction"] * robot["wheel_torque_max"],
            "traction_use": drive["dynamic_traction_use_max"],
            "margin_m": drive["dynamic_margin_min"]}


def side_by_side(ctx, other, fig, key, keys):
    """fig[key]: the figures `keys` of the run `other` when its JSON is in the same folder (the
    same experiment without what this run adds, run before it)."""
    path = os.path.join(ctx.out, f"{other}.json")
    if os.path.exists(path):
        with open(path) as f:
            o = json.load(f)["figures"]
        fig[key] = {k: o.get(k) for k in keys}


def dynamic_summary(bag, t0, T, stack):
    """What drive_node predicted and limited (chassis_state) during the run: the samples each
    dynamic bound decided, those slowing down, the largest predicted wheel torque and traction
    use (a lifted wheel's is infinite), the smallest predicted dynamic margin; and with the
    limiter off, the samples where it would have acted: the prediction beyond the run's bounds
    (drive.yaml's dynamic_* and the parameter set's torque limits)."""
    cs = bag.cs
    sel = (cs["t"] >= t0) & (cs["t"] <= t0 + T)
    if not np.any(sel):
        return None
    with open(stack.drive_cfg) as f:
        drive = yaml.safe_load(f)
    with open(stack.params) as f:
        params = yaml.safe_load(f)
    torque_max = drive["dynamic_torque_fraction"] * np.array(
        [params["wheel_torque_max"], params["platform_torque_max"]])
    beyond = ((np.maximum(np.abs(cs["torque_left"][sel]), np.abs(cs["torque_right"][sel]))
               > torque_max[0] * (1 + 1e-9))
              | (np.abs(cs["torque_platform"][sel]) > torque_max[1] * (1 + 1e-9))
              | (cs["traction_use_predicted"][sel] > drive["dynamic_traction_use_max"] + 1e-9)
              | (cs["tipover_margin_dynamic"][sel] < drive["dynamic_margin_min"] - 1e-9))
    limit = cs["limit"][sel]
    torque = np.abs(np.concatenate([cs["torque_left"][sel], cs["torque_right"][sel]]))
    return {"samples": int(np.sum(sel)),
            "would_act_samples": None if drive["dynamic_limits"] else int(np.sum(beyond)),
            "limited_samples": {n: int(np.sum(limit == k))
                                for k, n in ((7, "torque"), (8, "traction"), (9, "tip-over"))},
            "slowing_samples": int(np.sum(cs["dynamic_slowing"][sel] > 0)),
            "peak_predicted_wheel_torque_nm": float(np.max(torque)),
            "peak_predicted_traction_use": float(np.max(cs["traction_use_predicted"][sel])),
            "min_predicted_margin_m": float(np.min(cs["tipover_margin_dynamic"][sel]))}


def odometry_twist_error(bag, t_from, t_to):
    """The odometry's speed (its twist, in base_link) against the ground truth's at the odom
    messages' stamps between t_from and t_to: p50, p99, max of the difference [mm/s]."""
    od, g = bag.odom, bag.gt
    sel = (od["t"] >= t_from) & (od["t"] <= t_to)
    t = od["t"][sel]
    if len(t) == 0:
        return {"samples": 0, "speed_m_per_s": 0.0, "p50_mm_per_s": math.inf,
                "p99_mm_per_s": math.inf, "max_mm_per_s": math.inf}
    v_odom = np.hypot(od["vx"][sel], od["vy"][sel])
    v_true = np.hypot(np.interp(t, g["t"], g["vx"]), np.interp(t, g["t"], g["vy"]))
    e = 1e3 * np.abs(v_odom - v_true)
    return {"samples": int(len(t)), "speed_m_per_s": float(np.median(v_true)),
            "p50_mm_per_s": float(np.percentile(e, 50)), "p99_mm_per_s": float(np.percentile(e, 99)),
            "max_mm_per_s": float(np.max(e))}


# --------------------------------------------------------------------------------------------
# The MOBY experiments (paper 7.3, 7.4): forward, reverse, two hits.

def limiter_idle_check(d):
    """A run the limiter must leave alone: it limits no sample and never slows down."""
    limited = sum(d["limited_samples"].values())
    return Check("the dynamic limiter does not act", limited == 0 and d["slowing_samples"] == 0,
                 f"limited in {d['limited_samples']} of {d['samples']} chassis_state samples, "
                 f"slowing down in {d['slowing_samples']}; predicted wheel torque at most "
                 f"{d['peak_predicted_wheel_torque_nm']:.1f} N m, traction use "
                 f"{d['peak_predicted_traction_use']:.2f}, dynamic margin at least "
                 f"{d['min_predicted_margin_m']:.3f} m")


def experiment(ctx, compensated, dynamic=False):
    """The hits of Figs. 10-11; dynamic: with drive_node's dynamic limiter on, beside the run
    without it."""
    name = "experiment_compensated" if compensated else "experiment_uncompensated"
    run = name + ("_dynamic" if dynamic else "")
    scn, stack, t0, bag, log = play_scenario(ctx, name, run,
                                             {"dynamic_limits": True} if dynamic else None)
    name = run
    hits = scn.spec["hits"]
    T = scn.duration
    # Each hit's swing from the undisturbed heading, by the runner's own summary of both runs.
    ours = closed_loop_summary(scn, ctx, name, bag, t0, T)["disturbances"]
    runner = scn.summary.get("disturbances", [])
    fig = {"hits": ours, "runner_hits": runner, "link": link_summary(log, t0, t0 + T),
           "dynamic_limiter": dynamic_summary(bag, t0, T, stack)}
    checks = []
    if compensated:
        for i, (h, r) in enumerate(zip(ours, runner), 1):
            checks.append(Check(f"hit {i}: swing under 90 deg",
                                h["max_heading_deviation_deg"] < 90,
                                f"{h['max_heading_deviation_deg']:.1f} deg (runner "
                                f"{r['max_heading_deviation_deg']:.1f})"))
            checks.append(Check(f"hit {i}: back within a few degrees",
                                h["final_heading_deviation_deg"] < 5,
                                f"{h['final_heading_deviation_deg']:.2f} deg off at the next hit "
                                f"or the end (bound 5; runner "
                                f"{r['final_heading_deviation_deg']:.2f})"))
    else:
        h = ours[0]
        checks.append(Check("hit 1 starts a flip near 180 deg",
                            h["final_heading_deviation_deg"] > 150,
                            f"{h['final_heading_deviation_deg']:.1f} deg when hit 2 comes, "
                            f"largest {h['max_heading_deviation_deg']:.1f} (runner "
                            f"{runner[0]['final_heading_deviation_deg']:.1f})"))
    if dynamic:
        d = fig["dynamic_limiter"]
        side_by_side(ctx, run.replace("_dynamic", ""), fig, "without_the_limiter",
                     ("hits", "dynamic_limiter"))
        if compensated:
            # The compensation's turn back after each hit's largest swing asks up to 0.9 of
            # the traction the bounds allow 0.8 of (the run without the limiter, 9 of 4000
            # samples): the limiter trims that turn, there and nowhere else.
            cs = bag.cs
            sel = (cs["t"] >= t0) & (cs["t"] <= t0 + T) & (cs["limit"] >= 7)
            at = cs["t"][sel] - t0
            near = [min(abs(t - h["t_max_heading_deviation_s"]) for h in ours) for t in at]
            limited = sum(d["limited_samples"].values())
            checks.append(Check(
                "the dynamic limiter acts only on the turn back after a hit",
                limited <= 0.01 * d["samples"] and d["slowing_samples"] == 0
                and all(x <= 1.0 for x in near),
                f"limited in {d['limited_samples']} of {d['samples']} chassis_state samples "
                f"(bound 1 %), at most {max(near, default=0.0):.2f} s from a hit's largest "
                f"swing (bound 1 s), slowing down in {d['slowing_samples']}"))
        else:
            checks.append(limiter_idle_check(d))
    checks.append(Check("the link stayed up", fig["link"]["bridge_states"] == [1],
                        f"bridge states {fig['link']['bridge_states']} (1: RUNNING)"))
    moments = {"before_hit": hits[0]["start"] - 1.0,
               "largest_swing": ours[0]["t_max_heading_deviation_s"],
               "after_recovery": (hits[1]["start"] - 0.5) if len(hits) > 1 else T}
    return finish(ctx, name, stack, bag, t0, T, fig, checks, {}, moments)


# --------------------------------------------------------------------------------------------
# The impact (Fig. 9): a blow on the caster fork through physics_node's service.

# Fig. 9 is the Lagrangian model's, where the wheels cannot slip. The blow needs 5.2 times the
# friction the parameter set's mu 0.8 gives (the runner's peak traction use), so the no-slip
# run has a floor of mu 6; on mu 0.8 the wheels slide and the chassis spins away (impact_slip).
NO_SLIP_MU = 6.0


def impact(ctx, slip=False):
    from geometry_msgs.msg import Point, Vector3
    import rospy
    from offset_diff_drive.srv import ApplyForce

    name = "impact_slip" if slip else "impact"
    scn = Scenario("impact", ctx.oddrive, ctx.out)
    physics = scn.physics_overrides()
    if not slip:
        physics.update(mu_rolling=NO_SLIP_MU, mu_lateral=NO_SLIP_MU)
    # The scenario's compensation region (the whole pull region), not drive.yaml's +-25 deg
    # band, which the deflection leaves.
    drive = scn.drive_overrides()
    stack = Stack(name, ctx.out, params=scn.spec["params"], physics=physics, drive=drive)
    blow = scn.spec["impacts"][0]
    sent = {}

    def hit(t):
        if "t" in sent or t < blow["start"]:
            return
        cs = ctx.live.fresh("chassis")
        gt = ctx.live.truth_pose()
        th_c = gt[2] + cs.chassis_yaw  # towards the chassis' left, as the scenario says
        f = blow["force"]
        req = dict(body=blow["point"], force=Vector3(-f * math.sin(th_c), f * math.cos(th_c), 0),
                   offset=Point(0, 0, 0), duration=blow["duration"])
        sent["t"] = t
        sent["wall"] = time.time()
        r = rospy.ServiceProxy("/physics_node/apply_force", ApplyForce)(**req)
        if not r.success:
            raise RuntimeError(f"apply_force refused: {r.message}")

    def body():
        rospy.wait_for_service("/physics_node/apply_force", timeout=10)
        return drive_scenario(ctx, name, scn, extra=hit)

    t0 = run_stack(ctx, name, stack, body)
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    t_hit = sent["wall"] - t0
    T = scn.duration
    # The blow went out when the command's clock passed its start: the runner's clock is moved
    # by the difference, so that its summary measures from the blow as sent.
    late = t_hit - blow["start"]
    ours = closed_loop_summary(scn, ctx, name, bag, t0, T, shift=late)["disturbances"][0]
    t_max = ours["t_max_heading_deviation_s"] + late
    d = scn.summary["disturbances"][0]
    # The same blow on the ODE model through the scenario runner, on the same floor: the
    # closed loop's figure against the model's, and both against the Lagrangian one (d).
    floor = {"mu_rolling": physics.get("mu_rolling", -1.0),
             "mu_lateral": physics.get("mu_lateral", -1.0)}
    ode_run = Scenario("impact", ctx.oddrive, ctx.out, model="ode", variant={"physics": floor},
                       tag=f"{name}.ode")
    ode = ode_run.summary["disturbances"][0]
    # The ODE run's traction use after the blow's first step (whose impulse the soft contact
    # takes in one step), at 1 kHz.
    tr = ode_run.traj
    after_onset = tr["t"] > blow["start"] + 2 * scn.spec["dt"]
    use_after_onset = float(np.nanmax(np.where(np.isfinite(tr["traction_use_max"]),
                                               tr["traction_use_max"], np.nan)[after_onset]))
    # The drive recovers the heading it measures: odometry, which the blow's tyre slip leaves
    # off by the difference of the two platform headings.
    by_odometry = closed_loop_summary(scn, ctx, name, bag, t0, T, shift=late,
                                      heading="odometry")["disturbances"][0]
    end_odom = by_odometry["final_heading_deviation_deg"]
    odom_heading_error = math.degrees(
        float(np.interp(t0 + T, bag.gt["t"], np.unwrap(bag.gt["theta_p"])))
        - float(np.interp(t0 + T, bag.odom["t"], np.unwrap(bag.odom["theta_p"]))))
    # The path offset it leaves: the lateral distance from the x axis at the end.
    y_end = bag.truth_at(t0 + T)[1]
    fig = {"hit_at_s": t_hit, "max_deflection_deg": ours["max_heading_deviation_deg"],
           "runner_max_deflection_deg": d["max_heading_deviation_deg"],
           "runner_ode_max_deflection_deg": ode["max_heading_deviation_deg"],
           "runner_ode_deviation_at_end_deg": ode["final_heading_deviation_deg"],
           "deviation_at_end_deg": ours["final_heading_deviation_deg"],
           "deviation_at_end_by_odometry_deg": end_odom,
           "odometry_heading_error_at_end_deg": odom_heading_error,
           "lifted_samples": int(np.sum(bag.contacts["lifted"] > 0)),
           "runner_deviation_at_end_deg": d["final_heading_deviation_deg"],
           "back_within_1_deg_after_s": ours["recovery_time_s"],
           "runner_back_within_1_deg_after_s":
           d.get("recovery_time_s"), "path_offset_at_end_m": y_end,
           "peak_traction_use": float(np.max(bag.contacts["traction_use"])),
           "link": link_summary(log, t0, t0 + T)}
    use = fig["peak_traction_use"]
    if slip:
        checks = [Check("the wheels slide and the chassis is thrown round",
                        (use > 1.0 or fig["lifted_samples"]) and ours["max_heading_deviation_deg"] > 90,
                        f"traction use up to {use:.2f} on mu 0.8 ({fig['lifted_samples']} "
                        "samples with a wheel lifted), the chassis turned "
                        f"{ours['max_heading_deviation_deg']:.0f} deg (no-slip model: "
                        f"{d['max_heading_deviation_deg']:.1f})")]
        return finish(ctx, name, stack, bag, t0, T, fig, checks, {},
                      {"before_hit": t_hit - 0.5, "largest_swing": t_max})
    fig["runner_ode_traction_use_after_onset"] = use_after_onset
    checks = [Check("the mu 6 floor holds", use_after_onset < 1.0,
                    f"ODE run: traction use up to {use_after_onset:.2f} after the blow's first "
                    f"step; the closed loop's 50 Hz samples up to {use:.2f}"),
              Check("deflected as the ODE model is by the runner",
                    abs(ours["max_heading_deviation_deg"] - ode["max_heading_deviation_deg"])
                    < 0.1 * ode["max_heading_deviation_deg"],
                    f"{ours['max_heading_deviation_deg']:.1f} deg; runner: ODE "
                    f"{ode['max_heading_deviation_deg']:.1f}, Lagrangian "
                    f"{d['max_heading_deviation_deg']:.1f} (bound 10 % of the ODE figure)"),
              Check("returns to its orientation (as the drive measures it)", end_odom < 3,
                    f"{end_odom:.2f} deg off by odometry at the end (bound 3; runner "
                    f"{d['final_heading_deviation_deg']:.2f})"),
              Check("the rest is the odometry's heading error from the blow",
                    abs(ours["final_heading_deviation_deg"] - abs(odom_heading_error)) < 1.0,
                    f"{ours['final_heading_deviation_deg']:.2f} deg off by ground truth; the blow's "
                    f"tyre slip left the odometry's heading {odom_heading_error:.2f} deg off "
                    "(bound: within 1 deg of each other)"),
              Check("a path offset remains", abs(y_end) > 0.005,
                    f"{100 * y_end:.1f} cm off the line at the end")]
    moments = {"before_hit": t_hit - 0.5, "largest_swing": t_max,
               "after_recovery": T}
    return finish(ctx, name, stack, bag, t0, T, fig, checks, {}, moments)


# --------------------------------------------------------------------------------------------
# The planner: a 2D Nav Goal with strategy A, the arcs with strategy B.

def strategy_a_goal(ctx):
    from geometry_msgs.msg import PoseStamped
    import rospy

    name = "strategy_a_goal"
    goal_xy, goal_yaw = (-2.5, 0.6), 0.5  # as tests/ros/planner_a.test: pulling along -x
    stack = Stack(name, ctx.out, params="moby", planner={"strategy": "A"})

    def body():
        g = PoseStamped()
        g.header.frame_id = "odom"
        g.header.stamp = rospy.Time.now()
        g.pose.position.x, g.pose.position.y = goal_xy
        g.pose.orientation.z, g.pose.orientation.w = math.sin(goal_yaw / 2), math.cos(goal_yaw / 2)
        t0 = time.time()
        ctx.live.goal.publish(g)
        return t0, wait_arrival(ctx, name, 90.0)[0]

    (t0, T) = run_stack(ctx, name, stack, body)
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    x, y, th = bag.truth_at(t0 + T)
    err = math.hypot(x - goal_xy[0], y - goal_xy[1])
    dev = path_deviation(bag, t0, T)
    fig = {"arrived_after_s": T, "goal_error_m": err,
           "goal_yaw_error_rad": abs(math.remainder(th - goal_yaw, 2 * math.pi)),
           "max_distance_from_planned_path_m": dev, "replans": len(bag.plans()),
           "link": link_summary(log, t0, t0 + T)}
    checks = [Check("arrives at the goal", err < 0.1,
                    f"{100 * err:.1f} cm from it by ground truth (planner tolerance 10 cm; "
                    "tests/ros/planner_a.test with plc_emulator: 1.0 cm)"),
              Check("follows its plan", dev < 0.1,
                    f"at most {100 * dev:.1f} cm from the planned path (bound 10 cm; the "
                    "runner's strategy A on the arcs: 2.5 cm)")]
    return finish(ctx, name, stack, bag, t0, T, fig, checks, {}, {"end": T})


def drive_path(ctx, name, scn):
    """Publishes the scenario's path (its junction poses) to planner_node and waits until it has
    been driven: (t0 [wall clock of the publication], the time it took, the last status)."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    import rospy

    p = Path()
    p.header.frame_id = "odom"
    p.header.stamp = rospy.Time.now()
    for x, y, h in scn.poses():
        q = PoseStamped()
        q.header = p.header
        q.pose.position.x, q.pose.position.y = x, y
        q.pose.orientation.z, q.pose.orientation.w = math.sin(h / 2), math.cos(h / 2)
        p.poses.append(q)
    t0 = time.time()
    ctx.live.path.publish(p)
    return (t0,) + wait_arrival(ctx, name, 120.0, end_states="the path ended")


def strategy_b_arcs(ctx):
    name = "strategy_b_arcs"
    scn = Scenario("arcs", ctx.oddrive, ctx.out)
    cmd = scn.spec["command"]
    nodes = scn.node_parameters()
    # Lined up with the path as a user does it: pulling along its first heading (the runner
    # aligns the chassis to gamma_goal, 2.9 deg off; started that way, strategy B would join
    # the path `lookahead` along it, leaving the paper's first metre).
    physics = dict(nodes["physics_node"],
                   initial_chassis_yaw=math.radians(cmd["path"].get("heading_deg", 0.0)) + math.pi)
    stack = Stack(name, ctx.out, params=scn.spec["params"], physics=physics,
                  drive=nodes["drive_node"], planner=nodes["planner_node"])
    ref = scn.reference

    (t0, T, status) = run_stack(ctx, name, stack, lambda: drive_path(ctx, name, scn))
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    g = bag.gt
    sel = (g["t"] >= t0) & (g["t"] <= t0 + T)
    err = polyline_distance(np.stack([g["x"][sel], g["y"][sel]], axis=1), ref)
    runner = scn.summary["max_path_error_m"]
    # The runner from the same start: the closed loop cannot start as the file does, aligned to
    # gamma_goal of the first arc (2.9 deg from pure pull), since planner_node starts a path
    # only from the robot's pull direction; strategy B is open loop, so its error follows the
    # start (0.88 m from the aligned start, 0.22 m from pure pull, kinematically).
    ini = dict(scn.spec["initial"], theta_c_deg=math.degrees(physics["initial_chassis_yaw"]))
    ini.pop("align", None)
    same_start = Scenario("arcs", ctx.oddrive, ctx.out, variant={"initial": ini},
                          tag="pure_pull").summary
    x, y, _ = bag.truth_at(t0 + T)
    end = scn.poses()[-1]
    fig = {"ended_after_s": T, "planner_status": status.reason or "arrived",
           "max_path_error_m": float(np.max(err)), "final_path_error_m": float(err[-1]),
           "end_error_m": math.hypot(x - end[0], y - end[1]),
           "runner_final_path_error_m": scn.summary["final_path_error_m"],
           "runner_max_path_error_m": runner,
           "runner_same_start_max_path_error_m": same_start["max_path_error_m"],
           "runner_same_start_final_path_error_m": same_start["final_path_error_m"],
           "link": link_summary(log, t0, t0 + T)}
    ref_err = same_start["max_path_error_m"]
    checks = [Check("follows the arcs as the runner does", np.max(err) < ref_err + 0.1,
                    f"at most {np.max(err):.3f} m off the reference by ground truth; runner "
                    f"from the same start {ref_err:.3f} m (bound + 0.1 m), from the file's "
                    f"aligned start {runner:.3f} m")]
    return finish(ctx, name, stack, bag, t0, T, fig, checks, {}, {"end": T})


def strategy_b_loaded(ctx, dynamic):
    """config/scenarios/arcs_loaded.yaml through planner_node (strategy B) and drive_node with
    its dynamic limiter on; dynamic: planner_node's dynamic_limits too, the plan timed within
    the same bounds. Judged by how often drive_node's limiter acts on the plan (chassis_state),
    what the plan costs in time, and the path followed; the run without the dynamic profile
    side by side when it is in the same folder."""
    name = "strategy_b_loaded"
    run = name + ("_dynamic" if dynamic else "")
    with open(os.path.join(SCENARIOS, "arcs_loaded.yaml")) as f:
        command = dict(yaml.safe_load(f)["command"], dynamic_profile=dynamic)
    scn = Scenario("arcs_loaded", ctx.oddrive, ctx.out, variant={"command": command}, tag=run)
    cmd = scn.spec["command"]
    nodes = scn.node_parameters()  # planner_node's dynamic_limits: the variant's dynamic_profile
    # Pulling along the path's first heading (a line: gamma_goal is pure pull).
    physics = dict(nodes["physics_node"],
                   initial_chassis_yaw=math.radians(cmd["path"].get("heading_deg", 0.0)) + math.pi)
    stack = Stack(run, ctx.out, params=scn.spec["params"], physics=physics,
                  drive=dict(nodes["drive_node"], dynamic_limits=True),
                  planner=nodes["planner_node"],
                  params_set=nodes.get("parameter_set"))
    (t0, T, status) = run_stack(ctx, run, stack, lambda: drive_path(ctx, run, scn))
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    g = bag.gt
    sel = (g["t"] >= t0) & (g["t"] <= t0 + T)
    err = polyline_distance(np.stack([g["x"][sel], g["y"][sel]], axis=1), scn.reference)
    d = dynamic_summary(bag, t0, T, stack)
    cs = bag.cs
    mv = (cs["t"] >= t0) & (cs["t"] <= t0 + T) & (cs["speed_measured"] > 0.05)
    acting = mv & (cs["limit"] >= 7)  # LIMIT_TORQUE, LIMIT_TRACTION, LIMIT_TIPOVER
    scale = cs["limit_scale"]
    # How far the limiter held the plan back: the command's share it took off, over the moving
    # samples (limit_scale is the kinematic limits' and the dynamic one's together).
    held = float(np.mean(1.0 - np.minimum(scale[mv], 1.0))) if np.any(mv) else math.nan
    p5 = float(np.percentile(scale[acting], 5)) if np.any(acting) else 1.0
    runner = Scenario("arcs_loaded", ctx.oddrive, ctx.out, tag=run + ".limited",
                      variant={"command": command},
                      args=["--dynamic-limits", "--drive", stack.drive_cfg]).summary
    fig = {"ended_after_s": T, "planner_status": status.reason or "arrived",
           "max_path_error_m": float(np.max(err)), "final_path_error_m": float(err[-1]),
           "moving_samples": int(np.sum(mv)), "limiter_acting_samples": int(np.sum(acting)),
           "held_back_mean": held, "scale_p5_where_acting": p5,
           "peak_predicted_traction_use_not_acting": float(np.max(
               cs["traction_use_predicted"][mv & ~acting])) if np.any(mv & ~acting) else None,
           "dynamic_limiter": d, "runner_duration_s": scn.duration,
           "runner_rate_limited_steps": runner["rate_limited_steps"],
           "runner_max_path_error_m": runner["max_path_error_m"],
           "link": link_summary(log, t0, t0 + T)}
    # Where B's track ends (its first planned_path): where open loop ends.
    track_end = bag.plans()[0][1][-1]
    x_end, y_end, _ = bag.truth_at(t0 + T)
    track_gap = math.hypot(x_end - track_end[0], y_end - track_end[1])
    path_end = scn.poses()[-1]
    track_miss = math.hypot(track_end[0] - path_end[0], track_end[1] - path_end[1])
    fig.update(end_from_track_end_m=track_gap, track_end_from_path_end_m=track_miss)
    acted = (f"acting in {fig['limiter_acting_samples']} of {fig['moving_samples']} moving "
             f"chassis_state samples, taking {100 * held:.2f} % of the command on average, at "
             f"most {100 * (1 - p5):.0f} % in 95 % of them; the runner with the same limiter: "
             f"{runner['rate_limited_steps']} periods limited")
    if dynamic:
        side_by_side(ctx, name, fig, "with_the_trapezoid", (
            "ended_after_s", "planner_status", "limiter_acting_samples", "moving_samples",
            "held_back_mean", "scale_p5_where_acting", "max_path_error_m"))
        checks = [Check("drive_node's limiter holds the plan back by little",
                        held < 0.01 and p5 > 0.9, acted + " (bounds: 1 % on average, 10 %)"),
                  # Open loop, B ends where its own track (planned_path) ends, which is not
                  # the path's end: 9 cm from it here, so "arrived" within the 10 cm tolerance
                  # was luck (it held while the planner's odometry lagged the chassis, whose
                  # error the drive's compensation doubled).
                  Check("follows the path and its own track to the end",
                        np.max(err) < 0.3 and track_gap < 0.05,
                        f"at most {np.max(err):.3f} m off the reference by ground truth (bound "
                        f"0.3 m; the runner {runner['max_path_error_m']:.3f} m), ending "
                        f"{track_gap:.3f} m from where its track ends (bound 0.05 m; the track "
                        f"ends {track_miss:.3f} m from the path's end): {fig['planner_status']} "
                        f"after {T:.1f} s")]
    else:
        checks = [Check("on the trapezoid's plan drive_node's limiter holds the command back",
                        held > 0.02 and p5 < 0.9, acted + f" ({d and d['limited_samples']}; "
                        "bounds: more than 2 % on average, 10 % in 5 % of them)"),
                  Check("held back, the open-loop strategy B leaves the path",
                        np.max(err) > 0.3,
                        f"at most {np.max(err):.3f} m off the reference by ground truth (the "
                        f"runner with the limiter {runner['max_path_error_m']:.3f} m), "
                        f"{fig['planner_status']} after {T:.1f} s")]
    return finish(ctx, run, stack, bag, t0, T, fig, checks, {}, {"end": T})


def wait_arrival(ctx, name, timeout, end_states=None):
    """Waits for planner_node's status to say the goal is reached (or, for a path, that it has
    ended: strategy B is open loop and reports FAILED when it ends beyond the tolerance);
    returns the time it took and the last status."""
    import rospy
    from offset_diff_drive.msg import PlannerStatus

    state = {}
    sub = rospy.Subscriber("planner_node/status", PlannerStatus,
                           lambda m: state.update(m=m), queue_size=1)
    t0 = time.monotonic()
    try:
        seen_active = False
        next_line = 10.0
        while True:
            t = time.monotonic() - t0
            m = state.get("m")
            if m is not None:
                seen_active |= m.state == PlannerStatus.DRIVING
                if seen_active and m.state == PlannerStatus.ARRIVED:
                    return t, m
                if seen_active and m.state == PlannerStatus.FAILED and end_states and \
                        m.reason.startswith(end_states):
                    return t, m
                if m.state == PlannerStatus.FAILED:
                    raise RuntimeError(f"{name}: the planner failed: {m.reason}")
            if t > timeout:
                raise RuntimeError(f"{name}: not arrived after {timeout:.0f} s")
            if t >= next_line:
                print(f"  {name}: {t:.0f} s, planner state {m.state if m else None}", flush=True)
                next_line += 10.0
            time.sleep(0.05)
    finally:
        sub.unregister()


def path_deviation(bag, t0, T):
    """The largest distance of the ground truth from the plan in force at each instant."""
    g = bag.gt
    worst = 0.0
    plans = bag.plans()
    for i, (tp, pts) in enumerate(plans):
        t_next = plans[i + 1][0] if i + 1 < len(plans) else t0 + T
        sel = (g["t"] >= max(tp, t0)) & (g["t"] < t_next)
        if sel.any():
            d = polyline_distance(np.stack([g["x"][sel], g["y"][sel]], axis=1), pts)
            worst = max(worst, float(np.max(d)))
    return worst


# --------------------------------------------------------------------------------------------

def finish(ctx, name, stack, bag, t0, T, figures, checks, plots, moments):
    """Writes the run's summary (JSON) and plot, and returns the summary."""
    import plots as plotting
    summary = {"name": name, "params": stack.params_name, "bag": stack.bag,
               "lcm_log": stack.lcm_log, "t0_wall": t0,
               "duration_s": T, "figures": figures,
               "checks": [c.as_dict() for c in checks],
               "moments_s": moments, "ok": all(c.ok for c in checks)}
    summary["plot"] = plotting.run_plot(bag, t0, T, name, ctx.out, plots)
    with open(os.path.join(ctx.out, f"{name}.json"), "w") as f:
        json.dump(summary, f, indent=2, default=float)
    for c in checks:
        print(f"  {name}: {'ok  ' if c.ok else 'FAIL'} {c.name}: {c.detail}", flush=True)
    return summary


def payload_turn(ctx, dynamic):
    """The loaded robot turning its platform as it pulls (config/scenarios/payload_turn.yaml);
    dynamic: with drive_node's dynamic limiter. Judged by the ground truth's contacts: a wheel
    off the floor is a lifted sample, and the least normal load is positive exactly while the
    tip-over margin is. The time the limiter costs: how far the platform turned and the robot
    travelled in the same command, against the run without it when it is in the same folder."""
    name = "payload_turn"
    run = name + ("_dynamic" if dynamic else "")
    scn, stack, t0, bag, log = play_scenario(ctx, name, run,
                                             {"dynamic_limits": True} if dynamic else None)
    T = scn.duration
    ct = bag.contacts
    during = (ct["t"] >= t0) & (ct["t"] <= t0 + T)
    lifted = int(np.sum(ct["lifted"][during] > 0))
    first = ct["t"][during][ct["lifted"][during] > 0]
    tr = scn.traj
    runner_lifted = int(np.sum((tr["lifted_left"] + tr["lifted_right"] + tr["lifted_caster"]) > 0))
    since = f"from {first[0] - t0:.2f} s" if len(first) else "never"
    normal_min = float(np.min(ct["normal_min"][during]))
    g = bag.gt
    turned = np.unwrap(g["theta_p"][(g["t"] >= t0) & (g["t"] <= t0 + T)])
    fig = {"lifted_samples": lifted, "contact_samples": int(np.sum(during)),
           "first_lift_s": float(first[0] - t0) if len(first) else None,
           "min_normal_load_n": normal_min,
           "platform_turned_deg": float(np.degrees(turned[-1] - turned[0])),
           "runner_lifted_steps": runner_lifted, "runner_steps": len(tr["t"]),
           "runner_min_static_margin_m": scn.summary["min_tipover_margin_m"],
           "distance_travelled_m": bag.distance_travelled(t0, t0 + T),
           "dynamic_limiter": dynamic_summary(bag, t0, T, stack),
           "physics_node_summary": physics_summary(stack),
           "link": link_summary(log, t0, t0 + T)}
    if dynamic:
        limited = Scenario(name, ctx.oddrive, ctx.out, tag="limited",
                           args=["--dynamic-limits", "--drive", stack.drive_cfg])
        lt = limited.traj
        fig["runner_with_the_limiter"] = {
            "rate_limited_steps": limited.summary["rate_limited_steps"],
            "lifted_steps": int(np.sum((lt["lifted_left"] + lt["lifted_right"]
                                        + lt["lifted_caster"]) > 0)),
            "min_static_margin_m": limited.summary["min_tipover_margin_m"]}
        d = fig["dynamic_limiter"]
        side_by_side(ctx, name, fig, "without_the_limiter", (
            "lifted_samples", "first_lift_s", "min_normal_load_n", "platform_turned_deg",
            "distance_travelled_m"))
        checks = [Check("the dynamic limiter acts on the tip-over bound",
                        d is not None
                        and d["limited_samples"]["tip-over"] + d["slowing_samples"] > 0,
                        f"limited in {d and d['limited_samples']} of {d and d['samples']} "
                        f"chassis_state samples, slowing down in {d and d['slowing_samples']}; "
                        f"the smallest predicted dynamic margin "
                        f"{d and d['min_predicted_margin_m']:.3f} m"),
                  Check("no contact lifts and every normal load stays positive",
                        lifted == 0 and normal_min > 0.0,
                        f"a wheel off the floor in {lifted} of {int(np.sum(during))} contact "
                        f"samples ({since}); the least normal load by ground truth "
                        f"{normal_min:.1f} N; the runner with the limiter: "
                        f"{fig['runner_with_the_limiter']['lifted_steps']} lifted steps, its "
                        f"static margin down to "
                        f"{fig['runner_with_the_limiter']['min_static_margin_m']:.3f} m; the "
                        f"platform turned {fig['platform_turned_deg']:.0f} deg, the robot "
                        f"travelled {fig['distance_travelled_m']:.2f} m")]
    else:
        checks = [Check("a wheel lifts without a limiter, as in the runner",
                        lifted > 0 and runner_lifted > 0,
                        f"a wheel off the floor in {lifted} of {int(np.sum(during))} contact "
                        f"samples ({since}); the runner's ODE run in "
                        f"{runner_lifted} of {len(tr['t'])} steps, its static margin down to "
                        f"{scn.summary['min_tipover_margin_m']:.3f} m")]
    checks.append(Check("the link stayed up", fig["link"]["bridge_states"] == [1],
                        f"bridge states {fig['link']['bridge_states']} (1: RUNNING)"))
    return finish(ctx, run, stack, bag, t0, T, fig, checks, {},
                  moments={"start": 0.3, "middle": T / 2, "end": T + 1.0})


EXPERIMENTS = {
    "reversal_uncompensated": lambda ctx: reversal(ctx, False),
    "reversal_compensated": lambda ctx: reversal(ctx, True),
    "reversal_uncompensated_dynamic": lambda ctx: reversal(ctx, False, dynamic=True),
    "reversal_compensated_dynamic": lambda ctx: reversal(ctx, True, dynamic=True),
    "experiment_uncompensated": lambda ctx: experiment(ctx, False),
    "experiment_compensated": lambda ctx: experiment(ctx, True),
    "experiment_uncompensated_dynamic": lambda ctx: experiment(ctx, False, dynamic=True),
    "experiment_compensated_dynamic": lambda ctx: experiment(ctx, True, dynamic=True),
    "impact": impact,
    "payload_turn": lambda ctx: payload_turn(ctx, False),
    "payload_turn_dynamic": lambda ctx: payload_turn(ctx, True),
    "impact_slip": lambda ctx: impact(ctx, True),
    "strategy_a_goal": strategy_a_goal,
    "strategy_b_arcs": strategy_b_arcs,
    "strategy_b_loaded": lambda ctx: strategy_b_loaded(ctx, False),
    "strategy_b_loaded_dynamic": lambda ctx: strategy_b_loaded(ctx, True),
}
