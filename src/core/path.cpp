#include "offset_diff_drive/path.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace odd {

PathPose Segment::at(double s) const {
  const double turn = curvature * s;
  // Chord of length s sinc(turn/2) at the mean heading: exact for arcs and lines.
  const Vec2 pos = start + s * sinc(0.5 * turn) * unit(heading + 0.5 * turn);
  return {pos, heading + turn, curvature};
}

std::optional<Segment> Segment::arcThrough(const Vec2& a, double ha, const Vec2& b) {
  const Vec2 chord = b - a;
  const double len = chord.norm();
  if (len < 1e-12) return std::nullopt;
  const Vec2 t = unit(ha);
  // The tangent-chord angle is half the swept angle.
  const double delta = std::atan2(cross(t, chord), t.dot(chord));
  Segment s;
  s.start = a;
  s.heading = ha;
  s.curvature = 2.0 * std::sin(delta) / len;
  s.length = len / sinc(delta);
  return s;
}

double Segment::closest(const Vec2& x, double* distance) const {
  double s_best;
  if (std::abs(curvature) < 1e-12) {
    s_best = std::clamp((x - start).dot(unit(heading)), 0.0, length);
  } else {
    const double r = 1.0 / curvature;  // signed
    const Vec2 centre = start + r * unit(heading + kPi / 2.0);
    const Vec2 a = start - centre, b = x - centre;
    const double u = std::atan2(cross(a, b), a.dot(b));  // angle from start, CCW
    const double full = 2.0 * kPi / std::abs(curvature);
    double s = std::fmod(u / curvature, full);
    if (s < 0) s += full;
    if (s <= length) {
      s_best = s;
    } else {  // beyond the arc: the nearer end
      s_best = (x - at(0).position).norm() < (x - end().position).norm() ? 0.0 : length;
    }
  }
  if (distance) *distance = (x - at(s_best).position).norm();
  return s_best;
}

void Path::append(double curvature, double length) {
  if (!(length > 0.0) || !std::isfinite(length) || !std::isfinite(curvature)) {
    throw std::invalid_argument("Path::append: needs a finite curvature and a length > 0");
  }
  Segment s;
  if (segments_.empty()) {
    s.start = start_;
    s.heading = start_heading_;
  } else {
    const PathPose e = segments_.back().end();
    s.start = e.position;
    s.heading = e.heading;
  }
  s.curvature = curvature;
  s.length = length;
  appendSegment(s);
}

void Path::appendSegment(const Segment& s) {
  if (!(s.length > 0.0)) throw std::invalid_argument("Path::appendSegment: length must be > 0");
  if (segments_.empty()) {
    start_ = s.start;
    start_heading_ = s.heading;
  }
  segments_.push_back(s);
  cumulative_.push_back(length() + s.length);
}

size_t Path::segmentIndex(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  return std::min<size_t>(it - cumulative_.begin(), segments_.size() - 1);
}

PathPose Path::at(double s) const {
  if (segments_.empty()) return {start_, start_heading_, 0.0};
  s = std::clamp(s, 0.0, length());
  const size_t i = segmentIndex(s);
  return segments_[i].at(s - segmentStart(i));
}

double Path::closest(const Vec2& x, double* distance) const {
  double best_d = std::numeric_limits<double>::infinity(), best_s = 0.0;
  for (size_t i = 0; i < segments_.size(); ++i) {
    double d;
    const double s = segments_[i].closest(x, &d);
    if (d < best_d) {
      best_d = d;
      best_s = segmentStart(i) + s;
    }
  }
  if (distance) *distance = segments_.empty() ? (x - start_).norm() : best_d;
  return best_s;
}

Path Path::tail(double s) const {
  Path out;
  if (segments_.empty()) return out;
  s = std::clamp(s, 0.0, length());
  for (size_t i = segmentIndex(s); i < segments_.size(); ++i) {
    Segment seg = segments_[i];
    const double from = std::max(0.0, s - segmentStart(i));
    if (from > 0.0) {
      const PathPose p = seg.at(from);
      seg.start = p.position;
      seg.heading = p.heading;
      seg.length -= from;
    }
    if (seg.length > 1e-12) out.appendSegment(seg);
  }
  return out;
}

void Path::g1Gap(double* position_gap, double* heading_gap) const {
  double dp = 0, dh = 0;
  for (size_t i = 1; i < segments_.size(); ++i) {
    const PathPose e = segments_[i - 1].end();
    dp = std::max(dp, (e.position - segments_[i].start).norm());
    dh = std::max(dh, std::abs(wrapAngle(e.heading - segments_[i].heading)));
  }
  *position_gap = dp;
  *heading_gap = dh;
}

double Path::minRadius() const {
  double r = std::numeric_limits<double>::infinity();
  for (const Segment& s : segments_) {
    if (s.curvature != 0.0) r = std::min(r, 1.0 / std::abs(s.curvature));
  }
  return r;
}

std::vector<PathPose> Path::junctions() const {
  std::vector<PathPose> out;
  for (const Segment& s : segments_) out.push_back(s.at(0.0));
  if (!segments_.empty()) out.push_back(segments_.back().end());
  return out;
}

std::vector<Vec2> Path::polyline(double step) const {
  std::vector<Vec2> pts;
  const double len = length();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int i = 0; i <= n; ++i) pts.push_back(at(len * i / n).position);
  return pts;
}

std::optional<std::pair<Segment, Segment>> biarc(const Vec2& p0, double h0, const Vec2& p1,
                                                 double h1) {
  const Vec2 v = p1 - p0;
  if (v.norm() < 1e-12) return std::nullopt;
  const Vec2 t1 = unit(h0), t2 = unit(h1);
  const Vec2 t = t1 + t2;
  const double vt = v.dot(t), vv = v.dot(v);
  const double denom = 2.0 * (1.0 - t1.dot(t2));
  double d;
  if (denom < 1e-12) {  // parallel tangents
    const double vt2 = v.dot(t2);
    if (!(vt2 > 1e-12)) return std::nullopt;
    d = vv / (4.0 * vt2);
  } else {
    d = (-vt + std::sqrt(vt * vt + denom * vv)) / denom;
  }
  if (!(d > 1e-12)) return std::nullopt;
  const Vec2 joint = 0.5 * (p0 + d * t1 + p1 - d * t2);
  const std::optional<Segment> a = Segment::arcThrough(p0, h0, joint);
  if (!a) return std::nullopt;
  const std::optional<Segment> b = Segment::arcThrough(joint, a->end().heading, p1);
  if (!b) return std::nullopt;
  return std::make_pair(*a, *b);
}

namespace {
// Distance [m] from x to the segment a-b.
double segmentDistance(const Vec2& x, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0.0 ? std::clamp((x - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (x - (a + u * ab)).norm();
}
}  // namespace

std::vector<size_t> thinPolyline(const std::vector<Vec2>& points, double tolerance) {
  const size_t n = points.size();
  if (n == 0) return {};
  std::vector<bool> kept(n, false);
  kept.front() = kept.back() = true;
  // A run between kept points is split at its farthest point until all lie within tolerance.
  std::vector<std::pair<size_t, size_t>> runs;
  if (n > 1) runs.emplace_back(0, n - 1);
  while (!runs.empty()) {
    const auto [a, b] = runs.back();
    runs.pop_back();
    size_t far = a;
    double d_far = tolerance;
    for (size_t i = a + 1; i < b; ++i) {
      const double d = segmentDistance(points[i], points[a], points[b]);
      if (d > d_far) far = i, d_far = d;
    }
    if (far != a) {
      kept[far] = true;
      runs.emplace_back(a, far);
      runs.emplace_back(far, b);
    }
  }
  std::vector<size_t> out;
  for (size_t i = 0; i < n; ++i) {
    if (kept[i]) out.push_back(i);
  }
  return out;
}

std::optional<Path> filletedPolyline(const std::vector<Vec2>& points, double deviation,
                                     double min_radius, std::string* why) {
  const size_t n = points.size();
  if (n < 2) throw std::invalid_argument("filletedPolyline: at least two points");
  std::vector<double> length(n - 1), heading(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    const Vec2 d = points[k + 1] - points[k];
    length[k] = d.norm();
    heading[k] = std::atan2(d.y(), d.x());
    if (!(length[k] > 0.0)) throw std::invalid_argument("filletedPolyline: repeated point");
  }
  // Each inner corner's turn [rad], and the tangent length of its arc on each leg [m]: the
  // least an arc of min_radius takes, and what the widest within the deviation would.
  std::vector<double> turn(n, 0.0), least(n, 0.0), cut(n, 0.0);
  const auto corner = [&](size_t k) {
    std::ostringstream os;
    os.precision(3);
    os << "the corner at (" << points[k].x() << ", " << points[k].y() << ") m, turning "
       << rad2deg(turn[k]) << " deg";
    return os.str();
  };
  for (size_t k = 1; k + 1 < n; ++k) {
    turn[k] = wrapAngle(heading[k] - heading[k - 1]);
    const double half = 0.5 * std::abs(turn[k]);
    if (half >= deg2rad(89.5)) {
      *why = corner(k) + ", turns back";
      return std::nullopt;
    }
    if (half < 1e-9) continue;
    // An arc of radius r passes r (1 / cos(half) - 1) from the corner and takes r tan(half)
    // of each leg.
    const double widest = deviation / (1.0 / std::cos(half) - 1.0);
    least[k] = min_radius * std::tan(half);
    cut[k] =
        std::min(std::max(min_radius, widest) * std::tan(half), std::min(length[k - 1], length[k]));
  }
  // Each leg shared by its corners: the ends' legs whole to their one corner, a leg between two
  // corners as each needs. Where both want more than the leg, each gives up its share of the
  // excess down to its least; a leg shorter than the two leasts is refused.
  for (size_t k = 0; k + 1 < n; ++k) {
    const double need = least[k] + least[k + 1];
    if (need > length[k] * (1.0 + 1e-12)) {
      std::ostringstream os;
      os.precision(3);
      os << corner(least[k] > least[k + 1] ? k : k + 1) << ": its leg of " << length[k]
         << " m is shorter than arcs of the smallest radius, " << min_radius << " m, take (" << need
         << " m)";
      *why = os.str();
      return std::nullopt;
    }
    const double excess = cut[k] + cut[k + 1] - length[k];
    const double slack = (cut[k] - least[k]) + (cut[k + 1] - least[k + 1]);
    if (excess > 0.0 && slack > 0.0) {
      cut[k] -= excess * (cut[k] - least[k]) / slack;
      cut[k + 1] -= excess * (cut[k + 1] - least[k + 1]) / slack;
    }
  }
  Path path(points[0], heading[0]);
  for (size_t k = 0; k + 1 < n; ++k) {
    const double line = length[k] - cut[k] - cut[k + 1];
    if (line > 1e-9) path.append(0.0, line);
    const size_t c = k + 1;  // the corner at this leg's end
    if (c + 1 < n && cut[c] > 0.0) {
      const double r = cut[c] / std::tan(0.5 * std::abs(turn[c]));
      path.append(std::copysign(1.0 / r, turn[c]), r * std::abs(turn[c]));
    }
  }
  return path;
}

std::optional<Path> turnThenStraight(const Vec2& p0, double h0, double radius, const Vec2& p1,
                                     int side) {
  if (!(p0.allFinite() && p1.allFinite() && std::isfinite(h0) && radius > 0.0 &&
        std::isfinite(radius)) ||
      (p1 - p0).norm() < 1e-9) {
    return std::nullopt;
  }
  const Vec2 d = p1 - p0;
  const Vec2 ahead = unit(h0);
  if (std::abs(cross(ahead, d)) < 1e-9 * d.norm() && ahead.dot(d) > 0.0) {
    Path straight(p0, h0);
    straight.append(0.0, d.norm());
    return straight;
  }
  std::optional<Path> best;
  for (const double turn : {1.0, -1.0}) {  // left (CCW), right (CW)
    if (side != 0 && turn != side) continue;
    const Vec2 centre = p0 + turn * radius * perp(ahead);
    const Vec2 to_goal = p1 - centre;
    const double dc = to_goal.norm();
    if (dc < radius * (1.0 + 1e-9)) continue;  // p1 inside this circle: no tangent from it
    // The tangent point T seen from the centre lies acos(r / dc) before the goal's bearing on
    // the side of the turn: behind it for a left turn, ahead of it for a right turn.
    const double bearing = std::atan2(to_goal.y(), to_goal.x());
    const double at_start = std::atan2(p0.y() - centre.y(), p0.x() - centre.x());
    const double at_tangent = bearing - turn * std::acos(radius / dc);
    double sweep = turn * (at_tangent - at_start);  // the angle turned, in [0, 2 pi)
    sweep = std::fmod(std::fmod(sweep, 2.0 * kPi) + 2.0 * kPi, 2.0 * kPi);
    Path path(p0, h0);
    if (sweep * radius > 1e-9) path.append(turn / radius, sweep * radius);
    const double straight = std::sqrt(dc * dc - radius * radius);
    if (straight > 1e-9) path.append(0.0, straight);
    if (path.empty()) continue;
    if (!best || path.length() < best->length()) best = std::move(path);
  }
  return best;
}

}  // namespace odd
