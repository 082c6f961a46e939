"""The processes of one closed-loop run, as a user starts them: roslaunch sim.launch plc:=physics
(physics_node, plc_bridge, drive_node, planner_node, markers_node, robot_state_publisher),
record.launch for the bag and lcm-logger on the link. Every process is started in its own
process group and stopped by stop(), also when the run fails; stop() then checks by name that
none is left.

The caller runs inside a private network namespace (netns.enter()) with one roscore for the
whole session (Master), since rospy initialises a node once per process.
"""
import functools
import os
import signal
import subprocess
import time
import xml.etree.ElementTree as ET
import xmlrpc.client

import yaml

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIG = os.path.join(SOURCE, "config")
LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
# What a run may leave behind if stop() failed: checked by name after every run.
PROGRAMS = ("physics_node", "plc_bridge", "drive_node", "planner_node", "markers_node",
            "robot_state_publisher", "lcm-logger", "record")
NODE_NAMESPACES = ("/physics_node", "/plc_bridge", "/drive_node", "/planner_node", "/markers_node")
STACK_TOPICS = "/ground_truth/contacts"  # beside record.launch's list


@functools.lru_cache(maxsize=None)
def bridge_config(bin_dir):
    """The configuration plc_bridge runs with under sim.launch: config/bridge.yaml with the
    launch file's default bridge_args on top, as `plc_bridge --print-config` reports it (the
    offline link timeouts differ from the robot's). bin_dir holds the programs (oddrive's
    folder): rosrun did not find plc_bridge in colcon test's environment."""
    launch = ET.parse(os.path.join(SOURCE, "launch_files", "sim.launch")).getroot()
    args = next(a.get("default") for a in launch.iter("arg") if a.get("name") == "bridge_args")
    out = subprocess.run([os.path.join(bin_dir, "plc_bridge"), "--config",
                          os.path.join(CONFIG, "bridge.yaml"), *args.split(), "--print-config"],
                         check=True, capture_output=True, text=True).stdout
    return yaml.safe_load(out)


class ProcessLeft(RuntimeError):
    pass


def stop_group(proc, sig=signal.SIGINT, timeout=20.0):
    """Signals the process group of proc and waits; SIGKILL after timeout."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, sig)
        proc.wait(timeout=timeout)
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)


def _netns(pid):
    try:
        return os.readlink(f"/proc/{pid}/ns/net")
    except OSError:
        return None


def pids_of(name):
    """The pids of processes whose executable name is name (pgrep -x) in this process's network
    namespace: this session's, not those of other tests running beside it in theirs."""
    out = subprocess.run(["pgrep", "-x", name[:15]], capture_output=True, text=True).stdout
    ours = _netns("self")
    return [int(p) for p in out.split() if _netns(p) == ours]


def leftovers():
    return {n: pids_of(n) for n in PROGRAMS if pids_of(n)}


class Master:
    """roscore for the session, on its own port; stopped by stop()."""

    def __init__(self, port, log_dir):
        self.port = port
        self.uri = f"http://localhost:{port}"
        os.environ.update(ROS_MASTER_URI=self.uri, ROS_HOSTNAME="localhost",
                          PYENV_VERSION="system")
        self.log = open(os.path.join(log_dir, "roscore.log"), "w")
        try:
            self.proc = start_roscore(port, self.log)
        except RuntimeError:
            self.log.close()
            raise

    def stop(self):
        stop_group(self.proc)
        self.log.close()


def start_roscore(port, log, env=None):
    """roscore on port, returned once it answers (its parameter server holds /run_id). A
    roslaunch started earlier would find no master, declare a run_id of its own and then refuse
    the one roscore sets ('run_id on parameter server does not match')."""
    proc = subprocess.Popen(["roscore", "-p", str(port)], stdout=log, stderr=subprocess.STDOUT,
                            env=env, start_new_session=True)
    check_env = dict(env or os.environ, ROS_MASTER_URI=f"http://localhost:{port}")
    deadline = time.monotonic() + 30
    while subprocess.run(["rosparam", "get", "/run_id"], capture_output=True,
                         env=check_env).returncode:
        if time.monotonic() > deadline or proc.poll() is not None:
            stop_group(proc)
            raise RuntimeError(f"roscore did not come up on port {port} in 30 s")
        time.sleep(0.3)
    return proc


def write_config(base, overrides, path):
    """base (a YAML file of config/) with the keys of overrides replaced, written to path."""
    with open(base) as f:
        cfg = yaml.safe_load(f) or {}
    cfg.update(overrides)
    with open(path, "w") as f:
        # rosparam reads 1e+07 as a string: write floats in full.
        yaml.safe_dump(cfg, f, default_flow_style=None)
    return path


class Stack:
    """sim.launch plc:=physics with the configuration of one run, the bag and the LCM log.

    physics, drive and planner are overrides of config/physics.yaml, drive.yaml and planner.yaml;
    params names a parameter set of config/params; params_set, when given, is the set both nodes
    load instead (a mapping, `oddrive nodes`' parameter_set: the named one with a payload)."""

    def __init__(self, name, out_dir, params="moby", physics=None, drive=None, planner=None,
                 launch_args=(), record=True, params_set=None):
        self.name = name
        self.out_dir = out_dir = os.path.abspath(out_dir)  # handed to roslaunch's nodes
        self.params_name = params
        self.params = os.path.join(CONFIG, "params", f"{params}.yaml")
        self.bag = os.path.join(out_dir, f"{name}.bag")
        self.lcm_log = os.path.join(out_dir, f"{name}.lcmlog")
        # The nodes' configuration of this run, kept beside its bag (OUT/NAME.config/).
        self.config_dir = os.path.join(out_dir, f"{name}.config")
        os.makedirs(self.config_dir, exist_ok=True)
        self.physics_cfg = write_config(os.path.join(CONFIG, "physics.yaml"), physics or {},
                                        os.path.join(self.config_dir, "physics.yaml"))
        self.drive_cfg = write_config(os.path.join(CONFIG, "drive.yaml"), drive or {},
                                      os.path.join(self.config_dir, "drive.yaml"))
        self.planner_cfg = write_config(os.path.join(CONFIG, "planner.yaml"), planner or {},
                                        os.path.join(self.config_dir, "planner.yaml"))
        if params_set is not None:
            self.params_name = f"{params}_with_payload"
            self.params = os.path.join(self.config_dir, f"{self.params_name}.yaml")
            with open(self.params, "w") as f:
                yaml.safe_dump(params_set, f)
        self.launch_args = list(launch_args)
        self.record = record
        self.procs = {}
        self.logs = []

    def spawn(self, key, argv):
        """Starts argv as part of this run (stopped by stop()), its output in NAME.key.log."""
        log = open(os.path.join(self.out_dir, f"{self.name}.{key}.log"), "w")
        self.logs.append(log)
        self.procs[key] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                           start_new_session=True)

    def log_text(self, key):
        with open(os.path.join(self.out_dir, f"{self.name}.{key}.log")) as f:
            return f.read()

    def start(self):
        # A run's parameters must not leak into the next: rosparam load adds and replaces keys
        # but keeps the others (an initial_chassis_yaw set for one run would stay for all).
        master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
        for ns in NODE_NAMESPACES:
            master.deleteParam("/e2e", ns)  # an error code, not an exception, when absent
        for f in (self.bag, self.lcm_log):
            if os.path.exists(f):
                os.remove(f)
        if self.record:
            self.spawn("lcm_logger", ["lcm-logger", f"--lcm-url={LCM_URL}", "-f", "-q", self.lcm_log])
        self.spawn("sim", ["roslaunch", "offset_diff_drive", "sim.launch", "plc:=physics",
                            f"params:={self.params}", f"physics_config:={self.physics_cfg}",
                            f"drive_config:={self.drive_cfg}",
                            f"planner_config:={self.planner_cfg}"] + self.launch_args)
        if self.record:
            self.spawn("record", ["roslaunch", "offset_diff_drive", "record.launch",
                                   f"bag:={self.bag[:-4]}", f"extra_topics:={STACK_TOPICS}"])

    def pid(self, program):
        """The pid of a program of this run (the newest of that name)."""
        pids = pids_of(program)
        if not pids:
            raise RuntimeError(f"{program} is not running")
        return max(pids)

    def alive(self, key="sim"):
        return self.procs[key].poll() is None

    def stop(self):
        """Stops the recorder first (so the bag closes cleanly), then the stack, then the LCM log;
        raises ProcessLeft if anything of the run is still running afterwards."""
        order = ["record"] + [k for k in self.procs if k not in ("record", "sim", "lcm_logger")]
        for key in order + ["sim", "lcm_logger"]:
            if key in self.procs:
                stop_group(self.procs[key], timeout=30.0)
        for log in self.logs:
            log.close()
        deadline = time.monotonic() + 10
        while leftovers() and time.monotonic() < deadline:
            time.sleep(0.2)
        left = leftovers()
        for pids in left.values():
            for p in pids:
                try:
                    os.kill(p, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        if left:
            raise ProcessLeft(f"{self.name}: still running after stop: {left}")
        if self.record and os.path.exists(self.bag + ".active"):
            # rosbag record was killed before it closed the bag: reindex it.
            subprocess.run(["rosbag", "reindex", self.bag + ".active"], capture_output=True)
            os.replace(self.bag + ".active", self.bag)
