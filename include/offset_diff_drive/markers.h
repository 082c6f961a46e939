// What RViz shows of one ChassisState (markers_node draws these, live or from a bag): the push
// and pull regions around the platform axis and the compensation region on the floor, under the
// robot model; above it the input and output velocities and the gamma_goal direction, the
// caster fork and wheel at beta coloured by whether it trails, the support triangle with the
// centre of mass coloured by the tip-over margin; and a text beside the robot that says what the
// drive is doing (region, gamma_err, compensation, the acting limit, the bridge). ROS-free; the
// node only turns each Shape into a visualization_msgs/Marker.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/params.h"
#include "offset_diff_drive/regions.h"

namespace odd::viz {

struct Colour {
  float r = 0, g = 0, b = 0, a = 1;
};
// The colours docs/ros.md gives (markers_node).
constexpr Colour kPushColour{0.1f, 0.75f, 0.2f, 0.35f};   ///< push region: green
constexpr Colour kPullColour{0.85f, 0.1f, 0.1f, 0.35f};   ///< pull region: red
constexpr Colour kTrailing{0.1f, 0.75f, 0.2f, 1.0f};      ///< caster trailing: green
constexpr Colour kLeading{0.95f, 0.2f, 0.1f, 1.0f};       ///< caster leading (unstable): red

/// A point in a shape's frame [m].
struct Point {
  double x = 0, y = 0, z = 0;
};

/// One marker: a namespace with a stable id, its frame (kChassisFrame or "base_link"), the kind,
/// points (triangle corners, line ends, arrow tail and head, sphere centres, the text's place)
/// and a colour.
struct Shape {
  enum class Kind { kTriangles, kLines, kArrow, kSpheres, kText };
  std::string ns;
  int id = 0;
  std::string frame;
  Kind kind = Kind::kTriangles;
  std::vector<Point> points;
  Colour colour;
  double width = 0.01;  ///< [m] line width, arrow shaft diameter, sphere diameter, text height
  std::string text{};   ///< kText: the lines to show
};

/// The fields of a ChassisState that the markers need (angles [rad], speeds [m/s]).
struct ChassisView {
  double chassis_yaw = 0;  ///< theta_c - theta_p
  double beta = -kPi / 2;
  double gamma_in = kPi, gamma_out = kPi, gamma_goal = kPi, gamma_measured = kPi;
  double speed_in = 0, speed_out = 0, speed_measured = 0;
  bool compensation_enabled = false;
  // For the text: the measured motion's region, eq. 25's error and status, the limit that
  // decided the command and the bridge's state, by name ("" when unknown).
  Region region_measured = Region::kNeutral;
  double gamma_err = 0;
  CompensationStatus compensation = CompensationStatus::kDisabled;
  std::string limit = "none", bridge = "";
  bool enabled = true;
  /// The zero-moment point in base_link [m] and its margin, when the drive predicts them
  /// (chassis_state); unknown: drawn at the centre of mass.
  bool zmp_known = false;
  Vec2 zmp = Vec2::Zero();
  double margin_dynamic = 0.0;
};

struct MarkerSettings {
  double region_radius = 0.6;  ///< [m] of the push/pull half-discs
  double arrow_scale = 2.0;    ///< [m per m/s] of the velocity arrows
  double height = 0.002;       ///< [m] above the floor: the regions, under the robot model
  double margin_ok = 0.05;     ///< [m] tip-over margin drawn green above, yellow below, red < 0
};

/// Every shape for one state; the same namespaces and ids every time (so RViz replaces them).
std::vector<Shape> chassisShapes(const RobotParams& p, const CompensationRegion& region,
                                 const ChassisView& s, const MarkerSettings& m = {});

/// The text beside the robot: "PULL  gamma_err +3.1 deg", "compensation applied", "limit none",
/// "bridge running" (and "DISABLED" first when the drive is).
std::string statusText(const ChassisView& s);

/// The colour of a tip-over margin [m]: green above margin_ok, yellow down to 0, red below.
Colour marginColour(double margin, double margin_ok);

/// Whether the caster trails: its contact lies behind its joint for the measured motion (the
/// stable configuration); leading is the pull case's unstable equilibrium.
bool casterTrails(double beta, double gamma_measured);

}  // namespace odd::viz
