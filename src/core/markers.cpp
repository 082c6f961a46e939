#include "offset_diff_drive/markers.h"

#include <cmath>
#include <cstdio>

#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/robot_description.h"
#include "offset_diff_drive/stability.h"

namespace odd::viz {
namespace {

constexpr int kSegments = 24;  // per half-disc

Point at(const Vec2& v, double z) {
  return {v.x(), v.y(), z};
}

// A fan of triangles from the origin between two directions [rad] in the chassis frame.
std::vector<Point> sector(double from, double to, double radius, double z) {
  std::vector<Point> pts;
  const int n = std::max(2, static_cast<int>(std::ceil(kSegments * (to - from) / kPi)));
  for (int i = 0; i < n; ++i) {
    const double a = from + (to - from) * i / n, b = from + (to - from) * (i + 1) / n;
    pts.push_back({0, 0, z});
    pts.push_back(at(radius * unit(a), z));
    pts.push_back(at(radius * unit(b), z));
  }
  return pts;
}

Shape arrow(const std::string& ns, double gamma, double length, const Colour& c, double z,
            double width) {
  Shape s{ns, 0, kChassisFrame, Shape::Kind::kArrow, {}, c, width};
  s.points = {{0, 0, z}, at(length * unit(gamma), z)};
  return s;
}

}  // namespace

Colour marginColour(double margin, double margin_ok) {
  if (margin < 0) return {0.9f, 0.1f, 0.1f, 0.9f};
  if (margin < margin_ok) return {0.95f, 0.8f, 0.1f, 0.9f};
  return {0.1f, 0.75f, 0.2f, 0.9f};
}

std::string statusText(const ChassisView& s) {
  const char* region = s.region_measured == Region::kPull   ? "PULL"
                       : s.region_measured == Region::kPush ? "PUSH"
                                                            : "at rest";
  char first[80];
  std::snprintf(first, sizeof first, "%s  gamma_err %+.1f deg", region, rad2deg(s.gamma_err));
  std::string text = s.enabled ? "" : "DISABLED\n";
  text += first;
  text += std::string("\ncompensation ") + toString(s.compensation);
  text += "\nlimit " + s.limit;
  text += "\nbridge " + (s.bridge.empty() ? std::string("silent") : s.bridge);
  return text;
}

bool casterTrails(double beta, double gamma_measured) {
  // Fork direction f from the joint to the contact, in the chassis frame: (sin b, -cos b).
  return casterFork(0.0, beta).dot(unit(gamma_measured)) < 0.0;
}

std::vector<Shape> chassisShapes(const RobotParams& p, const CompensationRegion& region,
                                 const ChassisView& s, const MarkerSettings& m) {
  std::vector<Shape> out;
  // The regions on the floor, under the robot model; the diagrams above it, so that neither
  // hides the other from above.
  const double z = m.height, r = m.region_radius, top = robotTop(p) + 0.02;
  // Regions around the platform axis in the chassis frame: push where cos(gamma) > 0 (towards
  // +e1), pull behind; the neutral-steering line between them (docs/design.md#model-conventions).
  out.push_back({"push_region", 0, kChassisFrame, Shape::Kind::kTriangles,
                 sector(-kPi / 2, kPi / 2, r, z), kPushColour});
  out.push_back({"pull_region", 0, kChassisFrame, Shape::Kind::kTriangles,
                 sector(kPi / 2, 3 * kPi / 2, r, z), kPullColour});
  out.push_back({"neutral_line", 0, kChassisFrame, Shape::Kind::kLines,
                 {{0, -r, z}, {0, r, z}}, {0.9f, 0.9f, 0.9f, 0.9f}, 0.01});
  // The compensation region at the input's speed: its bands as wedges about pure pull.
  Shape comp{"compensation_region", 0, kChassisFrame, Shape::Kind::kTriangles, {},
             {0.95f, 0.6f, 0.1f, s.compensation_enabled ? 0.45f : 0.0f}};
  for (const CompensationBand& b : region.bands()) {
    if (s.speed_in >= b.speed_min && s.speed_in < b.speed_max) {
      const auto w = sector(kPi + b.offset_min, kPi + b.offset_max, 0.8 * r, z + 0.002);
      comp.points.insert(comp.points.end(), w.begin(), w.end());
    }
  }
  if (comp.points.empty() || !s.compensation_enabled) {
    comp.points = sector(kPi, kPi + 1e-3, 1e-3, z);  // keep the id alive, invisible
    comp.colour.a = 0.0f;
  }
  out.push_back(comp);
  // Velocities: input (blue), output (white), measured (green), and gamma_goal (a line).
  out.push_back(arrow("velocity_input", s.gamma_in, m.arrow_scale * s.speed_in,
                      {0.2f, 0.45f, 1.0f, 1.0f}, top + 0.01, 0.03));
  out.push_back(arrow("velocity_output", s.gamma_out, m.arrow_scale * s.speed_out,
                      {1.0f, 1.0f, 1.0f, 1.0f}, top + 0.015, 0.03));
  out.push_back(arrow("velocity_measured", s.gamma_measured, m.arrow_scale * s.speed_measured,
                      {0.1f, 0.9f, 0.4f, 1.0f}, top + 0.02, 0.02));
  out.push_back({"gamma_goal", 0, kChassisFrame, Shape::Kind::kLines,
                 {{0, 0, top + 0.01}, at(r * unit(s.gamma_goal), top + 0.01)},
                 {1.0f, 0.85f, 0.1f, 1.0f}, 0.015});
  // The caster: fork from C to K, and the wheel at K, green trailing, red leading.
  const Vec2 c(p.d4, 0.0);
  const Vec2 k = c + p.d3 * casterFork(0.0, s.beta);
  const Colour caster = casterTrails(s.beta, s.gamma_measured) ? kTrailing : kLeading;
  out.push_back({"caster_fork", 0, kChassisFrame, Shape::Kind::kLines,
                 {at(c, top + 0.03), at(k, top + 0.03)}, caster, 0.02});
  out.push_back({"caster_wheel", 0, kChassisFrame, Shape::Kind::kSpheres, {at(k, top + 0.03)},
                 caster, 2 * p.Rc});
  // The support triangle and the centre of mass, in base_link (the payload turns with it).
  const Configuration q = Configuration::fromPose(0, 0, 0, s.chassis_yaw, s.beta);
  const Support sup = support(p, q);
  const Colour mc = marginColour(sup.tipoverMargin(), m.margin_ok);
  Shape tri{"support_triangle", 0, "base_link", Shape::Kind::kLines, {}, mc, 0.015};
  for (int i = 0; i < 3; ++i) {
    tri.points.push_back(at(sup.triangle[i], top + 0.005));
    tri.points.push_back(at(sup.triangle[(i + 1) % 3], top + 0.005));
  }
  out.push_back(tri);
  out.push_back({"centre_of_mass", 0, "base_link", Shape::Kind::kSpheres, {at(sup.com, top + 0.01)},
                 mc, 0.06});
  // Beside it the zero-moment point (docs/model.md#load-transfer-and-the-zero-moment-point), a
  // ring in the colour of the dynamic margin: where the weight and the inertial forces meet.
  const Vec2 zmp = s.zmp_known ? s.zmp : sup.com;
  const Colour zc = marginColour(s.zmp_known ? s.margin_dynamic : sup.tipoverMargin(), m.margin_ok);
  Shape ring{"zero_moment_point", 0, "base_link", Shape::Kind::kLines, {}, zc, 0.012};
  constexpr int kSides = 16;
  for (int i = 0; i < kSides; ++i) {
    ring.points.push_back(at(zmp + 0.06 * unit(2 * kPi * i / kSides), top + 0.012));
    ring.points.push_back(at(zmp + 0.06 * unit(2 * kPi * (i + 1) / kSides), top + 0.012));
  }
  out.push_back(ring);
  // The text, beside the region disc (towards -y of base_link), above everything.
  Shape text{"status_text", 0, "base_link", Shape::Kind::kText, {{0.0, -(r + 0.3), top + 0.1}},
             {1.0f, 1.0f, 1.0f, 1.0f}, 0.09};
  text.text = statusText(s);
  out.push_back(text);
  return out;
}

}  // namespace odd::viz
