"""RViz pictures of recorded runs, as a user makes them: replay.launch (rosbag play, markers_node,
robot_state_publisher and RViz with the package's view) on an Xvfb display, with its own
roscore, and a screenshot (xwd) when the bag's clock reaches each moment that matters. Every
picture is checked: it must show the robot's platform with the region markers around it, so a
blank or black picture fails."""
import os
import re
import select
import subprocess
import time
from contextlib import contextmanager

import numpy as np
import rosbag
import rospy
from PIL import Image
from std_srvs.srv import SetBool

from experiments import Check
from stack import CONFIG, start_roscore, stop_group

DISPLAY = ":97"
RVIZ_DELAY = 12.0  # [s] rosbag play waits for RViz to come up under Xvfb (software GL)
SIZE = (1280, 800)
SETTLE = 10.0  # [s] at most, paused at a moment, for RViz to draw what it has received


def classify(rgb):
    """Masks of the colours the view is made of: the pull (red) and push (green) halves of the
    region disc and the platform (blue, the URDF's 'platform' material), as drawn on the dark
    background (DESIGN of config/rviz and markers: colours in src/core/markers.cpp)."""
    r, g, b = (rgb[..., i].astype(float) for i in range(3))
    red = (r > 60) & (r > 1.6 * g) & (r > 1.6 * b)
    green = (g > 60) & (g > 1.4 * r) & (g > 1.15 * b)
    blue = (b > 90) & (b > 1.3 * r) & (b > 1.05 * g)
    return red, green, blue


def view_area(rgb):
    """The 3D view of the screenshot: the rows and columns mostly of its background colour
    (the commonest colour), so that RViz's panels (blue labels among them) are left out."""
    flat = rgb.reshape(-1, 3)
    colours, counts = np.unique(flat[:: 7], axis=0, return_counts=True)
    bg = colours[np.argmax(counts)].astype(int)
    near = np.all(np.abs(rgb.astype(int) - bg) <= 8, axis=2)
    rows = np.nonzero(near.mean(axis=1) > 0.4)[0]
    cols = np.nonzero(near.mean(axis=0) > 0.4)[0]
    if len(rows) == 0 or len(cols) == 0:
        return rgb
    return rgb[rows.min():rows.max() + 1, cols.min():cols.max() + 1]


def check_picture(path_or_array, min_pixels=400):
    """(ok, why): the picture shows the platform, with both region colours around it."""
    rgb = (np.asarray(Image.open(path_or_array).convert("RGB"))
           if isinstance(path_or_array, str) else path_or_array)
    rgb = view_area(rgb)
    red, green, blue = classify(rgb)
    counts = {"pull red": int(red.sum()), "push green": int(green.sum()),
              "platform blue": int(blue.sum())}
    missing = [k for k, n in counts.items() if n < min_pixels]
    if missing:
        return False, f"too few pixels of {', '.join(missing)}: {counts}"
    ys, xs = np.nonzero(blue)
    cy, cx = ys.mean(), xs.mean()
    ry, rx = np.nonzero(red | green)
    inside = ry.min() <= cy <= ry.max() and rx.min() <= cx <= rx.max()
    # Region pixels near the platform: within 150 px of its centre.
    near = int(np.sum((ry - cy) ** 2 + (rx - cx) ** 2 < 150 ** 2))
    if not inside or near < min_pixels:
        return False, (f"the region markers are not where the platform is (platform at "
                       f"{cx:.0f}, {cy:.0f}; {near} region pixels within 150 px)")
    return True, (f"platform at ({cx:.0f}, {cy:.0f}) px of the {rgb.shape[1]}x{rgb.shape[0]} "
                  f"view with {near} region pixels around it; {counts}")


def session_home(out_dir):
    """The HOME of Xvfb, roscore and RViz: RViz keeps its settings in HOME/.rviz and Mesa, for
    Xvfb's GLX and RViz alike, its shader cache in HOME/.cache; a home of the session's own
    keeps them in the output folder."""
    home = os.path.join(out_dir, "rviz_home")
    os.makedirs(home, exist_ok=True)  # RViz aborts if it cannot make HOME/.rviz
    return dict(HOME=home, XDG_CACHE_HOME=os.path.join(home, ".cache"))


class Display:
    def __init__(self, out_dir):
        self.proc = subprocess.Popen(["Xvfb", DISPLAY, "-screen", "0", f"{SIZE[0]}x{SIZE[1]}x24",
                                      "-nolisten", "tcp"], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, start_new_session=True,
                                     env=dict(os.environ, **session_home(out_dir)))
        time.sleep(1.0)

    def screenshot(self, path):
        xwd = subprocess.run(["xwd", "-root", "-silent", "-display", DISPLAY],
                             capture_output=True, check=True).stdout
        subprocess.run(["/usr/bin/convert", "xwd:-", path], input=xwd, check=True)

    def stop(self):
        stop_group(self.proc)


def replay_stopped(replay, bag_time, t0, tail):
    """Why the replay stopped short: roslaunch's exit, or how far the bag's clock got, with the
    last line roslaunch printed."""
    code = replay.poll()
    where = ("the bag's clock never showed" if bag_time is None
             else f"the bag's clock stopped {bag_time - t0:.1f} s into the run")
    lines = [l for l in tail.decode(errors="replace").splitlines() if l.strip()]
    last = lines[-1].strip()[-200:] if lines else "nothing"
    ended = "timed out" if code is None else f"roslaunch exited with {code}"
    return f"{ended}, {where}; its last line: {last}"


@contextmanager
def master(port):
    """This process's ROS calls go to the render's master (rospy reads ROS_MASTER_URI per call)."""
    old = os.environ.get("ROS_MASTER_URI")
    os.environ["ROS_MASTER_URI"] = f"http://localhost:{port}"
    try:
        yield
    finally:
        if old is None:
            del os.environ["ROS_MASTER_URI"]
        else:
            os.environ["ROS_MASTER_URI"] = old


def set_paused(port, paused):
    """rosbag play's own pause (its ~pause_playback service); None, or why it failed."""
    try:
        with master(port):
            rospy.ServiceProxy("/play/pause_playback", SetBool)(paused)
        return None
    except (rospy.ServiceException, OSError) as e:
        return f"pause_playback failed: {e}"


def settled_picture(display, path, port):
    """The screenshot at a moment: the replay paused there, RViz given up to SETTLE s to draw
    the markers it has received (software GL under Xvfb on a busy machine lags the bag), then
    the playback resumed. Returns (ok, why) of the last screenshot taken."""
    failed = set_paused(port, True)
    t_end = time.monotonic() + SETTLE
    try:
        while True:
            display.screenshot(path)
            ok, why = check_picture(path)
            if ok or failed or time.monotonic() >= t_end:
                return ok, why + (f" ({failed})" if failed else "")
            time.sleep(0.5)
    finally:
        if not failed:
            set_paused(port, False)


def render_bag(summary, out_dir, port, display):
    """Screenshots of one run's bag at its moments; returns {moment: (path, ok, why)}."""
    bag_path = summary["bag"]
    with rosbag.Bag(bag_path) as b:
        bag_start = b.get_start_time()
    t0 = summary["t0_wall"]
    moments = sorted(summary["moments_s"].items(), key=lambda kv: kv[1])
    start = max(0.0, t0 + moments[0][1] - bag_start - 3.0)
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}", DISPLAY=DISPLAY,
               LIBGL_ALWAYS_SOFTWARE="1", **session_home(out_dir))
    params = summary.get("params", "moby")
    log = open(os.path.join(out_dir, f"{summary['name']}.render.log"), "wb")
    try:
        core = start_roscore(port, log, env)
    except RuntimeError as e:
        log.close()
        return {name: (None, False, str(e)) for name, _ in moments}
    out = {}
    try:
        replay = subprocess.Popen(
            ["roslaunch", "offset_diff_drive", "replay.launch", f"bag:={bag_path}",
             f"params:={os.path.join(CONFIG, 'params', params + '.yaml')}",
             f"start:={start:.2f}", f"delay:={RVIZ_DELAY}"],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            buf = b""
            bag_time = None
            pending = list(moments)
            deadline = (time.monotonic() + 60 + RVIZ_DELAY + moments[-1][1] - moments[0][1]
                        + SETTLE * len(moments))
            while pending and time.monotonic() < deadline and replay.poll() is None:
                ready, _, _ = select.select([replay.stdout], [], [], 0.05)
                if ready:
                    chunk = os.read(replay.stdout.fileno(), 65536)
                    log.write(chunk)
                    buf = (buf + chunk)[-4096:]
                    times = re.findall(rb"Bag Time:\s+(\d+\.\d+)", buf)
                    if times:
                        bag_time = float(times[-1])
                while pending and bag_time is not None and bag_time >= t0 + pending[0][1]:
                    name, _ = pending.pop(0)
                    path = os.path.join(out_dir, f"{summary['name']}.{name}.png")
                    out[name] = (path,) + settled_picture(display, path, port)
            if pending:
                why = replay_stopped(replay, bag_time, t0, buf)
            for name, at in pending:
                out[name] = (None, False, f"the replay did not reach this moment ({at:.1f} s "
                             f"into the run): {why}")
        finally:
            stop_group(replay)
    finally:
        stop_group(core)
        log.close()
    return out


def render_all(results, out_dir, port, only=None):
    """Pictures of every run that has a bag (of those named in only, if given); adds their
    checks to each run's summary."""
    display = Display(out_dir)
    try:
        # The check must be able to fail: a black and a blank picture are refused.
        black = np.zeros((SIZE[1], SIZE[0], 3), np.uint8)
        grey = np.full((SIZE[1], SIZE[0], 3), 48, np.uint8)
        selftest = [Check("the picture check refuses a black and a blank picture",
                          not check_picture(black)[0] and not check_picture(grey)[0],
                          "a black and a uniform grey 1280x800 picture are refused")]
        out = {"render": {"name": "render", "ok": all(c.ok for c in selftest),
                          "checks": [c.as_dict() for c in selftest]}}
        for name, s in results.items():
            if not s.get("bag") or not os.path.exists(s["bag"]) or (only and name not in only):
                continue
            print(f"render: {name} at {', '.join(s['moments_s'])}", flush=True)
            shots = render_bag(s, out_dir, port, display)
            s["pictures"] = {m: p for m, (p, _, _) in shots.items()}
            for m, (p, ok, why) in shots.items():
                s["checks"].append(Check(f"picture '{m}' shows the robot and the regions", ok,
                                         why).as_dict())
                print(f"  render: {'ok  ' if ok else 'FAIL'} {name}.{m}: {why}", flush=True)
            s["ok"] = all(c["ok"] for c in s["checks"])
        return out
    finally:
        display.stop()
