"""A run's bag as arrays: the time series its summary and plots are made of. Times are the
messages' header stamps in seconds (wall clock, live), so they line up with the LCM log."""
import math

import numpy as np
import rosbag


def yaw_of(q):
    """The heading of a quaternion (geometry_msgs) about z [rad]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class BagData:
    def __init__(self, path):
        cs, gt, od, ct = [], [], [], []
        self.diagnostics = []  # (t, name, level, message, {key: value})
        self.planned_paths = []  # (t, array N x 2); empty when planner_node cleared it
        self.cmd_vel = []  # (receipt t, vx, vy, wz): Twist has no stamp
        with rosbag.Bag(path) as bag:
            for topic, m, t in bag.read_messages():
                if topic == "/chassis_state":
                    cs.append((m.header.stamp.to_sec(), m.theta_c, m.chassis_yaw, m.phi, m.beta,
                               m.region, m.region_measured, m.compensation, m.bridge_state,
                               m.speed_measured, m.gamma_measured, m.gamma_goal, m.gamma_err,
                               m.tipover_margin, float(m.enabled), *m.axis_rates_commanded,
                               *m.axis_rates_measured, m.limit_scale, m.limit,
                               float(m.dynamic_slowing), *m.torque_predicted,
                               max(m.traction_use_predicted), m.tipover_margin_dynamic,
                               m.tipover_margin_at_stop))
                elif topic == "/ground_truth/odom":
                    p, v = m.pose.pose, m.twist.twist
                    gt.append((m.header.stamp.to_sec(), p.position.x, p.position.y,
                               yaw_of(p.orientation), v.linear.x, v.linear.y, v.angular.z))
                elif topic == "/odom":
                    p, v = m.pose.pose, m.twist.twist
                    od.append((m.header.stamp.to_sec(), p.position.x, p.position.y,
                               yaw_of(p.orientation), v.linear.x, v.linear.y, v.angular.z))
                elif topic == "/ground_truth/contacts":
                    # A lifted wheel has no friction to use (physics_node says inf): left out,
                    # and counted in lifted.
                    use = max([c.traction_use for c in m.contacts if not c.lifted] or [0.0])
                    slip = max(math.hypot(c.rolling_slip, c.lateral_slip) for c in m.contacts)
                    lifted = sum(c.lifted for c in m.contacts)
                    # The least normal load: positive exactly while the zero-moment point is
                    # inside the support triangle (the margin by ground truth is positive).
                    normal = min(0.0 if c.lifted else c.normal_force for c in m.contacts)
                    ct.append((m.header.stamp.to_sec(), use, slip, lifted, normal))
                elif topic == "/diagnostics":
                    for s in m.status:
                        self.diagnostics.append((m.header.stamp.to_sec(), s.name, s.level,
                                                 s.message, {v.key: v.value for v in s.values}))
                elif topic == "/planned_path":
                    pts = np.array([(q.pose.position.x, q.pose.position.y) for q in m.poses])
                    self.planned_paths.append((m.header.stamp.to_sec(), pts))
                elif topic == "/cmd_vel":
                    self.cmd_vel.append((t.to_sec(), m.linear.x, m.linear.y, m.angular.z))
        names = ("t theta_c chassis_yaw phi beta region region_measured compensation "
                 "bridge_state speed_measured gamma_measured gamma_goal gamma_err "
                 "tipover_margin enabled "
                 "cmd_left cmd_right cmd_platform meas_left meas_right meas_platform "
                 "limit_scale limit dynamic_slowing torque_left torque_right torque_platform "
                 "traction_use_predicted tipover_margin_dynamic tipover_margin_at_stop").split()
        self.cs = self._columns(cs, names)
        self.gt = self._columns(gt, "t x y theta_p vx vy wz".split())
        self.odom = self._columns(od, "t x y theta_p vx vy wz".split())  # twist in base_link
        self.contacts = self._columns(ct, "t traction_use slip lifted normal_min".split())
        if len(self.cs["t"]) == 0 or len(self.gt["t"]) == 0:
            raise ValueError(f"{path}: no chassis_state or no ground truth recorded")
        # The chassis heading by ground truth: the platform's true heading plus the measured
        # platform joint (theta_c - theta_p = chassis_yaw, exact from the encoder).
        th_p = np.interp(self.cs["t"], self.gt["t"], np.unwrap(self.gt["theta_p"]))
        self.cs["theta_c_true"] = np.unwrap(th_p + self.cs["chassis_yaw"])

    @staticmethod
    def _columns(rows, names):
        a = np.array(rows, dtype=float).reshape(-1, len(names))
        return {n: a[:, i] for i, n in enumerate(names)}

    def diag_series(self, name, key=None):
        """(t, level, message or the value of key) of one diagnostic status by name."""
        out = []
        for t, n, level, msg, values in self.diagnostics:
            if n == name:
                out.append((t, level, values.get(key) if key else msg))
        return out

    def plans(self):
        """The planned paths published, without the empty ones that cleared the last."""
        return [(t, p) for t, p in self.planned_paths if len(p) >= 2]

    @staticmethod
    def _pose_at(cols, t):
        return (float(np.interp(t, cols["t"], cols["x"])), float(np.interp(t, cols["t"], cols["y"])),
                float(np.interp(t, cols["t"], np.unwrap(cols["theta_p"]))))

    def truth_at(self, t):
        """Ground truth (x, y, theta_p) interpolated at time t."""
        return self._pose_at(self.gt, t)

    def odom_at(self, t):
        """The odometry's (x, y, theta_p) interpolated at time t."""
        return self._pose_at(self.odom, t)

    def distance_travelled(self, t0, t1):
        g = self.gt
        sel = (g["t"] >= t0) & (g["t"] <= t1)
        x, y = g["x"][sel], g["y"][sel]
        return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def polyline_distance(points, line):
    """Distance of each of points (N x 2) to the polyline line (M x 2)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
    out = np.empty(len(points))
    for i, p in enumerate(points):
        u = np.clip(np.sum((p - a) * ab, axis=1) / L2, 0.0, 1.0)
        d = a + u[:, None] * ab - p
        out[i] = np.sqrt(np.min(np.sum(d * d, axis=1)))
    return out
