"""Fault drills on the running stack, each with a measured figure: a process killed or stopped
while the robot drives, and a lossy link. Nothing is left running (stack.Stack.stop checks)."""
import math
import os
import re
import signal
import time

import numpy as np
import yaml

import lcmlog
from bagdata import BagData
from experiments import Check, Scenario, closed_loop_summary, finish, link_summary, run_stack
from live import BRIDGE_FAULT, BRIDGE_RUNNING
from stack import CONFIG, Stack, bridge_config

BRIDGE_STALE = 2
SPEED = 0.3  # [m/s] MOBY pulling along -x (the chassis starts with e1 along +x)


def _last_before(msgs, t):
    """The last (time, message) of msgs at or before t."""
    before = [m for m in msgs if m[0] <= t]
    if not before:
        raise RuntimeError("no message before the event")
    return before[-1]


def _wait_stopped(ctx, timeout=8.0, below=0.002):
    """Until the ground truth's speed is below `below` [m/s], then a second more."""
    ctx.live.wait(f"the robot to stand still (ground truth, below {1000 * below:.1f} mm/s)",
                  lambda: (ctx.live.truth_speed() or 1.0) < below, timeout)
    time.sleep(1.0)


def _at_rest_speed(ctx):
    """[m/s] the most the platform may still move when the bridge calls the axes at rest: each
    below standstill_velocity, so R w (1 + 2 d1 / d2) from the two wheels (moby). Disabled there,
    the simulated robot rolls on at that speed: it has no rolling resistance (docs/physics.md,
    "What it cannot represent")."""
    with open(os.path.join(CONFIG, "params", "moby.yaml")) as f:
        robot = yaml.safe_load(f)
    return (_bridge(ctx)["standstill_velocity"] * robot["R"]
            * (1.0 + 2.0 * robot["d1"] / robot["d2"]))


def _log_events(text, pattern):
    """Wall times of the log lines (roslaunch's '[ INFO] [1765...]: ...') matching pattern."""
    out = []
    for m in re.finditer(r"\[\s*\w+\]\s*\[(\d+\.\d+)\]: (.*)", text):
        if re.search(pattern, m.group(2)):
            out.append(float(m.group(1)))
    return out


def _bridge(ctx):
    """plc_bridge's configuration under sim.launch (the programs are beside oddrive)."""
    return bridge_config(os.path.dirname(ctx.oddrive))


def stopping_prediction(bridge, v, w_fast):
    """The stale ramp's stopping distance from the last command: the command is held for
    command_timeout, then the fastest axis falls at `deceleration` and the others in ratio, so
    the speed falls linearly over w_fast / deceleration: timeout v + v^2 / (2 a), a the linear
    deceleration that ramp gives."""
    t_ramp = w_fast / bridge["deceleration"]
    return bridge["command_timeout"] * v + v * t_ramp / 2.0, t_ramp


def cruise_then(ctx, act, vx, settle):
    """Drives at vx (odom, pulling) for settle seconds, then act(); keeps the command coming
    meanwhile, as an operator holding the stick, until act returns."""
    cruise = ctx.live.cruise(vx, 0.0)
    try:
        time.sleep(settle)
        return act()
    finally:
        cruise.stop()


def drive_node_killed(ctx):
    name = "drill_drive_node_killed"
    stack = Stack(name, ctx.out, params="moby", launch_args=["drive_required:=false"])
    ev = {}

    def kill():
        ev["kill"] = time.time()
        os.kill(stack.pid("drive_node"), signal.SIGKILL)
        _wait_stopped(ctx)
        return ev["kill"]

    t_kill = run_stack(ctx, name, stack, lambda: cruise_then(ctx, kill, -SPEED, 5.0))
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    t_last, _ = _last_before(log["ODD_AXIS_COMMAND"], t_kill)
    _, fb = _last_before(log["ODD_AXIS_FEEDBACK"], t_last)
    w_fast = max(abs(w) for w in fb["velocity"])
    g = bag.gt
    v = float(np.interp(t_last, g["t"], np.hypot(g["vx"], g["vy"])))
    predicted, t_ramp = stopping_prediction(_bridge(ctx), v, w_fast)
    measured = bag.distance_travelled(t_last, t_last + 5.0)
    sel = g["t"] >= t_last
    y0 = float(np.interp(t_last, g["t"], g["y"]))
    lateral = float(np.max(np.abs(g["y"][sel] - y0)))
    states = sorted({m["state"] for t, m in log["ODD_BRIDGE_STATUS"] if t > t_last})
    fig = {"speed_m_per_s": v, "fastest_axis_rad_per_s": w_fast,
           "command_timeout_s": _bridge(ctx)["command_timeout"],
           "deceleration_rad_per_s2": _bridge(ctx)["deceleration"], "ramp_s": t_ramp,
           "stopping_distance_m": measured, "predicted_m": predicted,
           "lateral_drift_while_stopping_m": lateral, "bridge_states_after": states,
           "link": link_summary(log)}
    checks = [
        # The drives' PI loops trail the ramp and add 0.3-1.0 cm (5.5-6.2 cm measured in
        # runs of one day): the bound leaves room for that and catches a ramp half as steep.
        Check("the stale ramp stops the robot where predicted",
              abs(measured - predicted) < 0.25 * predicted + 0.005,
              f"{100 * measured:.1f} cm by ground truth from the last command at {v:.3f} m/s; "
              f"timeout x v + v^2/(2a) = {100 * predicted:.1f} cm (bound 25 % + 5 mm)"),
        Check("stale, not a fault", BRIDGE_STALE in states and BRIDGE_FAULT not in states,
              f"bridge states after the last command {states} (2: STALE, 3: FAULT)"),
        Check("the stop keeps the direction", lateral < 0.01,
              f"{1000 * lateral:.1f} mm sideways while stopping (bound 10 mm)")]
    return finish(ctx, name, stack, bag, t_kill - 5.0, 7.0, fig, checks, {}, {"end": 6.0})


def physics_node_killed(ctx):
    from std_srvs.srv import Trigger
    import rospy

    name = "drill_physics_node_killed"
    stack = Stack(name, ctx.out, params="moby", launch_args=["physics_required:=false"])
    ev = {}

    def kill():
        ev["kill"] = time.time()
        os.kill(stack.pid("physics_node"), signal.SIGKILL)
        ctx.live.wait("the bridge to fault", lambda: ctx.live.bridge_state() == BRIDGE_FAULT,
                      3.0)
        ctx.live.wait("drive_node's ERROR on /diagnostics",
                      lambda: ctx.live.diag_level("drive_node: bridge") == 2, 5.0)
        ev["error"] = time.time()
        # A new physics_node, as an operator restarts it: its parameters are still on the
        # server. It starts at its initial pose with a new PLC session.
        stack.spawn("physics2", ["rosrun", "offset_diff_drive", "physics_node",
                                  "__name:=physics_node"])
        rospy.wait_for_service("/physics_node/reset_pose", timeout=20)
        time.sleep(1.0)
        ev["reset"] = time.time()
        r = rospy.ServiceProxy("/drive_node/reset_fault", Trigger)()
        if not r.success:
            raise RuntimeError(f"reset_fault refused: {r.message}")
        ctx.live.wait("the robot to drive again",
                      lambda: ctx.live.bridge_state() == BRIDGE_RUNNING
                      and (ctx.live.truth_speed() or 0) > 0.15, 10.0)
        ev["driving"] = time.time()
        time.sleep(2.0)
        return ev["kill"]

    # stop() stops the second physics_node too.
    t_kill = run_stack(ctx, name, stack, lambda: cruise_then(ctx, kill, -0.2, 4.0))
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    # On the bridge's CLOCK_MONOTONIC: the last feedback's kernel receive stamp and the loop's
    # time at the state change (LCM's receipt times add the hand-over to the LCM thread).
    faults = [m["monotonic_ns"] * 1e-9 for t, m in log["ODD_BRIDGE_STATUS"]
              if t > t_kill and m["state"] == BRIDGE_FAULT]
    t_fault = faults[0] if faults else math.inf
    # The last feedback before the fault (published to LCM maybe after the kill's instant).
    t_fb = max(m["monotonic_ns"] * 1e-9 for _, m in log["ODD_AXIS_FEEDBACK"]
               if m["monotonic_ns"] * 1e-9 < t_fault)
    errors = [t for t, n, lvl, _, _ in bag.diagnostics
              if n == "drive_node: bridge" and lvl == 2 and t > t_kill]
    g = bag.gt
    after = g["t"] > ev["driving"]
    v_again = float(np.median(np.hypot(g["vx"], g["vy"])[after])) if after.any() else 0.0
    timeout = _bridge(ctx)["feedback_timeout"]
    limit = timeout + 2 * _bridge(ctx)["period_ms"] * 1e-3
    fig = {"fault_after_last_feedback_s": t_fault - t_fb, "feedback_timeout_s": timeout,
           "drive_node_error_after_kill_s": (errors[0] - t_kill) if errors else None,
           "driving_again_after_reset_s": ev["driving"] - ev["reset"],
           "speed_after_reset_m_per_s": v_again, "link": link_summary(log)}
    checks = [
        Check("the bridge faults within its feedback timeout", t_fault - t_fb <= limit,
              f"FAULT {1000 * (t_fault - t_fb):.0f} ms after the last feedback (timeout "
              f"{1000 * timeout:.0f} ms + 2 periods)"),
        Check("drive_node reports ERROR on /diagnostics", bool(errors),
              f"'drive_node: bridge' at ERROR {errors[0] - t_kill:.2f} s after the kill"
              if errors else "no ERROR from drive_node in the bag"),
        Check("after a restart and ~reset_fault the robot drives again", v_again > 0.15,
              f"{v_again:.3f} m/s by ground truth, {ev['driving'] - ev['reset']:.2f} s after "
              "the reset (command 0.2)")]
    return finish(ctx, name, stack, bag, t_kill - 4.0, ev["driving"] + 2.0 - (t_kill - 4.0),
                  fig, checks, {}, {"end": 3.0})


def bridge_sigterm(ctx):
    name = "drill_bridge_sigterm"
    stack = Stack(name, ctx.out, params="moby", launch_args=["bridge_required:=false"])
    ev = {}
    at_rest = _at_rest_speed(ctx)

    def term():
        pid = stack.pid("plc_bridge")
        ev["term"] = time.time()
        os.kill(pid, signal.SIGTERM)
        _wait_stopped(ctx, below=at_rest)
        ev["bridge_gone"] = not os.path.exists(f"/proc/{pid}")
        return ev["term"]

    t_term = run_stack(ctx, name, stack, lambda: cruise_then(ctx, term, -0.2, 4.0))
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    text = stack.log_text("sim")
    disabled = [t for t in _log_events(text, r"physics_node: drives disabled") if t > t_term]
    timeouts = [t for t in _log_events(text, r"physics_node: TIMEOUT:") if t > t_term]
    t_dis = disabled[0] if disabled else math.inf
    g = bag.gt
    speed = np.hypot(g["vx"], g["vy"])
    v0 = float(np.interp(t_term, g["t"], speed))
    v_at_disable = float(np.interp(t_dis, g["t"], speed)) if disabled else None
    _, fb = _last_before(log["ODD_AXIS_FEEDBACK"], t_term)
    _, t_ramp = stopping_prediction(_bridge(ctx), v0, max(abs(w) for w in fb["velocity"]))
    # The bridge's stop ends at the disable; what the robot rolls after it is the stand-in's
    # missing rolling resistance, reported beside it.
    measured = bag.distance_travelled(t_term, t_dis if disabled else t_term + 5.0)
    coasted = bag.distance_travelled(t_dis, t_term + 5.0) if disabled else None
    summary_line = re.search(r"plc_bridge: stopped: .*", text)
    fig = {"speed_m_per_s": v0, "disable_after_sigterm_s": t_dis - t_term,
           "speed_at_disable_m_per_s": v_at_disable,
           "plc_timeout_after_sigterm_s": (timeouts[0] - t_term) if timeouts else None,
           "stopping_distance_m": measured, "ramp_prediction_m": v0 * t_ramp / 2.0,
           "rolled_after_disable_m": coasted,
           "bridge_summary": summary_line.group(0) if summary_line else None,
           "link": link_summary(log)}
    checks = [
        Check("the disable frame reaches physics_node before its own TIMEOUT",
              bool(disabled) and (not timeouts or t_dis < timeouts[0]),
              f"drives disabled by the bridge's frames {t_dis - t_term:.3f} s after SIGTERM"
              + (f", TIMEOUT {timeouts[0] - t_term:.3f} s" if timeouts else "")),
        Check("physics_node stops", bool(disabled) and measured < 2 * v0 * t_ramp / 2 + 0.01,
              f"stopping distance to the disable {100 * measured:.1f} cm (the ramp alone "
              f"{100 * v0 * t_ramp / 2:.1f} cm; bound twice that + 1 cm), "
              f"{v_at_disable if v_at_disable is None else round(v_at_disable, 4)} m/s when the "
              "drives were disabled"),
        Check("the drives are disabled at rest (category 1)",
              v_at_disable is not None and v_at_disable < at_rest,
              f"{v_at_disable if v_at_disable is None else round(1000 * v_at_disable, 1)} mm/s "
              f"by ground truth at the disable (at rest: below {1000 * at_rest:.1f} mm/s)"),
        Check("plc_bridge exited", ev["bridge_gone"] and summary_line is not None,
              "gone, with its summary" if ev["bridge_gone"] else "still running")]
    return finish(ctx, name, stack, bag, t_term - 4.0, 6.0, fig, checks, {}, {"end": 5.0})


def feedback_loss(ctx):
    """30 s of the compensated experiment's reverse (two hits) with 10 % of the replies dropped
    and 1 % corrupted by physics_node."""
    name = "drill_feedback_loss"
    scn = Scenario("experiment_compensated", ctx.oddrive, ctx.out)
    t_from, T = 40.0, 30.0  # the reverse, from its start: hits at 10 s and 22 s
    i = int(np.searchsorted(scn.traj["t"], t_from))
    tr = scn.traj
    physics = scn.physics_overrides()
    physics.update(initial_pose=[float(tr["x"][i]), float(tr["y"][i]), float(tr["theta_p"][i])],
                   initial_chassis_yaw=float(tr["theta_c"][i]), drop_fraction=0.1,
                   corrupt_fraction=0.01)
    stack = Stack(name, ctx.out, params=scn.spec["params"], physics=physics,
                  drive=scn.drive_overrides())

    def body():
        t0 = ctx.live.drive(lambda t: scn.command(t_from + t), T,
                            progress=lambda t: print(f"  {name}: {t:.0f} of {T:.0f} s",
                                                     flush=True) if int(t) % 10 == 0 else None)
        ctx.live.hold_zero(1.0)
        return time.time() - (time.monotonic() - t0)

    t0 = run_stack(ctx, name, stack, body)
    bag, log = BagData(stack.bag), lcmlog.read(stack.lcm_log)
    hits = [dict(h, start=h["start"] - t_from) for h in scn.spec["hits"]]
    # Both summarized by the runner's code on the scenario's clock, the runner's run over the
    # same window (the second hit's recovery is cut short by the window's end, 8 s after it, in
    # both).
    ours = closed_loop_summary(scn, ctx, name, bag, t0, T, shift=-t_from)["disturbances"]
    window = (tr["t"] >= t_from) & (tr["t"] <= t_from + T)
    runner = scn.summarize(f"{name}.runner", ctx.out, tr["t"][window],
                           {k: tr[k][window] for k in ("x", "y", "theta_p", "theta_c", "beta")}
                           )["disturbances"]
    st = log["ODD_BRIDGE_STATUS"]
    first, last = st[0][1], st[-1][1]
    received = last["feedback_received"] - first["feedback_received"]
    gaps = last["feedback_sequence_gaps"] - first["feedback_sequence_gaps"]
    crc = last["feedback_bad_crc"] - first["feedback_bad_crc"]
    sent = last["frames_sent"] - first["frames_sent"]
    states = link_summary(log, t0, t0 + T)["bridge_states"]
    fig = {"hits": ours, "frames_sent": sent, "feedback_received": received,
           "sequence_gaps": gaps, "bad_crc": crc, "loss_fraction": gaps / max(sent, 1),
           "corrupt_fraction": crc / max(sent, 1), "link": link_summary(log, t0, t0 + T)}
    fig["runner_hits"] = runner
    checks = [Check(f"hit {k}: the experiment's figures hold",
                    h["max_heading_deviation_deg"] < 90
                    and abs(h["max_heading_deviation_deg"] - r["max_heading_deviation_deg"]) < 5
                    and abs(h["final_heading_deviation_deg"] - r["final_heading_deviation_deg"])
                    < 5,
                    f"swing {h['max_heading_deviation_deg']:.1f} deg (runner "
                    f"{r['max_heading_deviation_deg']:.1f}), {h['final_heading_deviation_deg']:.2f}"
                    f" deg off at the next hit or the window's end (runner "
                    f"{r['final_heading_deviation_deg']:.2f}); bounds: under 90, within 5 of the "
                    "runner's")
              for k, (h, r) in enumerate(zip(ours, runner), 1)]
    checks += [
        Check("the counters show the loss", 0.07 < gaps / max(sent, 1) < 0.13
              and 0.003 < crc / max(sent, 1) < 0.02,
              f"{gaps} sequence gaps and {crc} bad CRCs in {sent} frames "
              f"({100 * gaps / max(sent, 1):.1f} % and {100 * crc / max(sent, 1):.2f} %)"),
        Check("nothing faults", states == [BRIDGE_RUNNING], f"bridge states {states}")]
    moments = {"before_hit": hits[0]["start"] - 1.0,
               "largest_swing": ours[0]["t_max_heading_deviation_s"] - t_from,
               "after_recovery": hits[1]["start"] - 0.5}
    return finish(ctx, name, stack, bag, t0, T, fig, checks, {}, moments)


DRILLS = {
    "drill_drive_node_killed": drive_node_killed,
    "drill_physics_node_killed": physics_node_killed,
    "drill_bridge_sigterm": bridge_sigterm,
    "drill_feedback_loss": feedback_loss,
}
