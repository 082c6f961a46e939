// Planar paths as chains of circular arcs and straight lines (paper section 5).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/angles.h"

namespace odd {

/// A point on a path: position [m], tangent heading [rad], signed curvature [1/m] (CCW > 0).
struct PathPose {
  Vec2 position;
  double heading;
  double curvature;
};

/// An arc (curvature != 0) or a line (curvature == 0) from `start` with tangent `heading`.
struct Segment {
  Vec2 start = Vec2::Zero();  ///< [m]
  double heading = 0;         ///< [rad]
  double curvature = 0;       ///< [1/m]
  double length = 0;          ///< [m], > 0

  /// The pose at arc length s in [0, length] [m] (exact, robust as curvature -> 0).
  PathPose at(double s) const;
  PathPose end() const { return at(length); }

  /// The arc from a with tangent heading ha [rad] that ends at b; empty if a == b.
  static std::optional<Segment> arcThrough(const Vec2& a, double ha, const Vec2& b);

  /// Arc length of the point of this segment closest to x, and that distance [m].
  double closest(const Vec2& x, double* distance) const;
};

/// A chain of segments. Chains built with `append` continue from the previous end, so they are
/// G1 (position and tangent continuous) by construction; `appendSegment` takes a segment as it
/// is, and `g1Gap` reports how far any joint is from continuity.
class Path {
 public:
  Path() = default;
  Path(const Vec2& start, double heading) : start_(start), start_heading_(heading) {}

  /// Continues the chain with an arc of signed curvature [1/m] (0: a line) and length [m] > 0.
  void append(double curvature, double length);
  /// Appends a segment as given (e.g. the pieces of a merge manoeuvre).
  void appendSegment(const Segment& s);

  bool empty() const { return segments_.empty(); }
  double length() const { return cumulative_.empty() ? 0.0 : cumulative_.back(); }
  const std::vector<Segment>& segments() const { return segments_; }
  /// Arc length at which segment i starts [m].
  double segmentStart(size_t i) const { return i == 0 ? 0.0 : cumulative_[i - 1]; }

  /// The pose at arc length s [m], clamped to [0, length()].
  PathPose at(double s) const;
  /// Arc length of the closest point to x [m], and its distance [m] in *distance (if given).
  double closest(const Vec2& x, double* distance = nullptr) const;
  /// The part from arc length s [m] to the end.
  Path tail(double s) const;
  /// Largest position gap [m] and tangent gap [rad] between consecutive segments.
  void g1Gap(double* position_gap, double* heading_gap) const;
  /// Smallest |radius| of any arc [m] (+inf for a path of lines).
  double minRadius() const;

  /// The poses where consecutive segments meet, with the start and the end: what a user sends
  /// as a nav_msgs/Path to planner_node, which joins them again (two poses on one circle by
  /// that circle's arc). Empty for an empty path.
  std::vector<PathPose> junctions() const;

  /// Points every `step` [m] (and the end), for plots.
  std::vector<Vec2> polyline(double step) const;

 private:
  size_t segmentIndex(double s) const;

  Vec2 start_ = Vec2::Zero();
  double start_heading_ = 0;
  std::vector<Segment> segments_;
  std::vector<double> cumulative_;  // end arc length of each segment
};

/// The G1 biarc from (p0, h0) to (p1, h1): two tangent arcs meeting with a common tangent, with
/// equal tangent lengths (Bolton's construction). Empty when the poses coincide or no biarc
/// with positive tangent lengths exists.
std::optional<std::pair<Segment, Segment>> biarc(const Vec2& p0, double h0, const Vec2& p1,
                                                 double h1);

/// The indices of the points a polyline keeps when thinned to within `tolerance` [m] of itself
/// (Douglas-Peucker, by the distance to each chord as a segment): its ends, and between them
/// the points that leave a chord by more than the tolerance. A global planner's plan of a point
/// per grid cell becomes its corners. Ascending.
std::vector<size_t> thinPolyline(const std::vector<Vec2>& points, double tolerance);

/// The path along a polyline's legs whose corners are rounded by arcs: at each corner the
/// widest arc that passes within `deviation` [m] of it, yet no tighter than `min_radius` [m];
/// where two corners' arcs want more of a leg than it has, each narrowed by its share, to
/// min_radius at most (an arc of radius r turning by a takes r tan(a/2) of each leg). Empty,
/// with why, when a corner turns back (by 179 deg or more) or a leg is shorter than arcs of
/// min_radius take. Points: at least two, each apart from the last.
std::optional<Path> filletedPolyline(const std::vector<Vec2>& points, double deviation,
                                     double min_radius, std::string* why);

/// The shortest path from (p0, h0) to the point p1 that turns on a circle of `radius` [m] > 0
/// (to the left or to the right) until it points at p1, then runs straight to it (a Dubins "CS"
/// path; the heading at p1 is free). A side whose circle holds p1 is skipped; the two circles
/// touch only at p0, so some side always serves. Empty when p1 is within 1e-9 m of p0 or the
/// input is not finite. The arc is left out when p1 lies straight ahead. With `side` 1 (left)
/// or -1 (right) only that side's turn is taken (empty where its circle holds p1).
std::optional<Path> turnThenStraight(const Vec2& p0, double h0, double radius, const Vec2& p1,
                                     int side = 0);

}  // namespace odd
