// Shared fixtures and named tolerances for the core tests.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>

#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/params.h"
#include "offset_diff_drive/path.h"

namespace odd::test {

constexpr double kRounding = 1e-12;          // [-] relative, rounding-level agreement
constexpr double kFdRelTolerance = 1e-7;     // [-] finite differences vs analytic
constexpr double kAngleTolerance = 1e-9;     // [rad]
constexpr double kPositionTolerance = 1e-9;  // [m]
constexpr double kG1Tolerance = 1e-9;        // [m] and [rad], gaps of a G1 path

/// How far the direction of b is from that of a: the largest component of the difference of the
/// unit vectors [-] (0 when one is a positive multiple of the other: the axis ratios kept).
inline double ratioError(const Vector3& a, const Vector3& b) {
  return (a.normalized() - b.normalized()).cwiseAbs().maxCoeff();
}

/// `call` throws config::Error, its message naming `words` (a key, a value, a file).
inline void expectRefusedNaming(const std::function<void()>& call, const std::string& words) {
  try {
    call();
    ADD_FAILURE() << "accepted; expected a refusal naming '" << words << "'";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

inline std::string sourcePath(const std::string& rel) {
  return std::string(ODD_SOURCE_DIR) + "/" + rel;
}

/// Writes a copy of the source-tree file `rel` with the first `from` replaced by `to` into the
/// temporary folder as `name`, and returns its path. A missing `from` fails the test.
inline std::string editedCopy(const std::string& rel, const std::string& from,
                              const std::string& to, const std::string& name) {
  std::ifstream in(sourcePath(rel));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "'" << from << "' is not in " << rel;
  } else {
    text.replace(at, from.size(), to);
  }
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

inline RobotParams otbot1() {
  return loadParams(sourcePath("config/params/otbot1.yaml"));
}
inline RobotParams moby() {
  return loadParams(sourcePath("config/params/moby.yaml"));
}
/// otbot1 with 60 kg at (0.15, 0.05) m on the platform, 0.7 m high: a robot that reaches the
/// dynamic bounds in an ordinary motion.
inline RobotParams otbot1Loaded() {
  RobotParams p = otbot1();
  p.payload_mass = 60.0;  // [kg]
  p.payload_x = 0.15;     // [m]
  p.payload_y = 0.05;
  p.h_payload = 0.7;
  return p;
}

// The paper's Fig. 10 path: a left arc, a right arc, a line; radii 5 and 8 m times scale.
inline Path fig10Path(double scale = 1.0) {
  Path path(Vec2::Zero(), 0.0);
  path.append(1.0 / (5.0 * scale), 5.0 * scale * deg2rad(60));
  path.append(-1.0 / (8.0 * scale), 8.0 * scale * deg2rad(90));
  path.append(0.0, 5.0);
  return path;
}

/// Random configurations with angles over full turns, fixed seed for reproducibility.
class RandomStates {
 public:
  explicit RandomStates(unsigned seed = 42) : gen_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  Configuration configuration() {
    Configuration c;
    for (int i = 0; i < 8; ++i) c.q[i] = uniform(-4.0, 4.0);
    return c;
  }
  Vector3 vector3(double scale) {
    return Vector3(uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale));
  }

 private:
  std::mt19937 gen_;
};

}  // namespace odd::test
