"""The operator's side of a closed-loop run: rospy publishers for what an operator or a user of
the planner sends (cmd_vel, a 2D Nav Goal, a reference path) and subscribers for what they watch
(chassis_state, ground truth, /diagnostics). The figures of a run come from its bag; what is
read here only decides when a phase starts and ends."""
import math
import threading
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry, Path

from offset_diff_drive.msg import ChassisState

from bagdata import yaw_of

BRIDGE_RUNNING = 1
BRIDGE_FAULT = 3


class Live:
    def __init__(self):
        rospy.init_node("e2e_driver", anonymous=True, disable_signals=True)
        self.lock = threading.Lock()
        self.chassis = None
        self.truth = None
        self.odom = None
        self.diag = {}  # status name -> (level, message, wall time)
        self.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=10, tcp_nodelay=True)
        self.goal = self.path = None
        self._latched()
        rospy.Subscriber("chassis_state", ChassisState, self._set("chassis"), queue_size=1)
        rospy.Subscriber("ground_truth/odom", Odometry, self._set("truth"), queue_size=1)
        rospy.Subscriber("odom", Odometry, self._set("odom"), queue_size=1)
        rospy.Subscriber("diagnostics", DiagnosticArray, self._on_diag, queue_size=20)

    def _set(self, attr):
        def cb(msg):
            with self.lock:
                setattr(self, attr, (msg, time.monotonic()))
        return cb

    def _on_diag(self, msg):
        with self.lock:
            for s in msg.status:
                self.diag[s.name] = (s.level, s.message, time.monotonic())

    def _latched(self):
        """The goal and path publishers, latched (a goal published before planner_node has
        connected still reaches it), new for each run: a latched message outlives its run, and
        the next run's planner_node took an earlier run's goal and path on connecting (the path
        accepted as soon as the odometry came, the run's own path then planned anew from the
        moving robot: 1.5 s of planning, and the odometry stale)."""
        for pub in (self.goal, self.path):
            if pub is not None:
                pub.unregister()
        self.goal = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        self.path = rospy.Publisher("path", Path, queue_size=1, latch=True)

    def forget(self):
        """Drops what the previous run left, so that wait_ready() sees the new stack's messages,
        and the previous run's latched goal and path."""
        with self.lock:
            self.chassis = self.truth = self.odom = None
            self.diag = {}
        self._latched()

    def fresh(self, attr, max_age=0.5):
        with self.lock:
            v = getattr(self, attr)
        if v is None or time.monotonic() - v[1] > max_age:
            return None
        return v[0]

    def wait(self, what, predicate, timeout):
        """Polls predicate() until it is true; RuntimeError naming what after timeout."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}")
            time.sleep(0.02)

    def wait_ready(self, timeout=40.0):
        """The stack is up: the bridge RUNNING, the drive enabled, ground truth coming."""
        def ready():
            cs, gt = self.fresh("chassis"), self.fresh("truth")
            return (cs is not None and gt is not None and cs.enabled
                    and cs.bridge_state == BRIDGE_RUNNING)
        self.wait("the stack (bridge RUNNING, drive enabled, ground truth)", ready, timeout)

    def bridge_state(self):
        cs = self.fresh("chassis")
        return None if cs is None else cs.bridge_state

    def truth_pose(self):
        gt = self.fresh("truth")
        if gt is None:
            return None
        p = gt.pose.pose
        return p.position.x, p.position.y, yaw_of(p.orientation)

    def truth_speed(self):
        gt = self.fresh("truth")
        if gt is None:
            return None
        v = gt.twist.twist.linear
        return math.hypot(v.x, v.y)

    def diag_level(self, name_part):
        """The worst level among the diagnostics whose name contains name_part, seen in the last
        3 s (DiagnosticStatus.OK/WARN/ERROR), or None."""
        now = time.monotonic()
        with self.lock:
            levels = [v[0] for k, v in self.diag.items() if name_part in k and now - v[2] < 3.0]
        return max(levels) if levels else None

    def diag_message(self, name):
        with self.lock:
            v = self.diag.get(name)
        return None if v is None else v[1]

    def send_world(self, vx, vy, wz):
        """A cmd_vel for a platform velocity given in odom: rotated into base_link by the
        odometry's platform heading, as an operator's teleop in the odom frame would."""
        od = self.fresh("odom", max_age=1.0)
        th = 0.0 if od is None else yaw_of(od.pose.pose.orientation)
        c, s = math.cos(th), math.sin(th)
        m = Twist()
        m.linear.x = c * vx + s * vy
        m.linear.y = -s * vx + c * vy
        m.angular.z = wz
        self.cmd.publish(m)

    def drive(self, velocity, duration, rate=250.0, progress=None):
        """Publishes send_world(*velocity(t)) at rate for duration seconds (absolute deadlines);
        progress(t) is called once a second."""
        t0 = time.monotonic()
        k = 0
        next_progress = 1.0
        while True:
            t = time.monotonic() - t0
            if t >= duration:
                break
            self.send_world(*velocity(t))
            if progress and t >= next_progress:
                progress(t)
                next_progress += 1.0
            k += 1
            time.sleep(max(0.0, t0 + k / rate - time.monotonic()))
        return t0

    def cruise(self, vx, vy, wz=0.0, rate=50.0):
        """Keeps publishing one velocity (odom frame) from a thread, as an operator holding a
        joystick, until the returned object's stop() is called."""
        done = threading.Event()

        def loop():
            while not done.wait(1.0 / rate):
                self.send_world(vx, vy, wz)
        th = threading.Thread(target=loop, daemon=True)
        th.start()

        class Cruise:
            def stop(self):
                done.set()
                th.join()
        return Cruise()

    def hold_zero(self, duration, rate=50.0):
        self.drive(lambda t: (0.0, 0.0, 0.0), duration, rate)
