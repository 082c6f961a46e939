// The core's private YAML helpers (src/core/yaml_util.cpp): every refusal names the key (or the
// section), and non-finite numbers come back for the caller to report. (Files are read by
// config::loadYamlFile: test_settings.)
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "../src/core/yaml_util.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::expectRefusedNaming;

TEST(YamlUtil, NumbersNonFiniteIncludedAndTextRefusedByKey) {
  const YAML::Node n = YAML::Load("{a: 1.5, b: .nan, c: -.inf, d: fast, e: [1, 2]}");
  EXPECT_DOUBLE_EQ(yaml::asDouble(n["a"], "a"), 1.5);
  EXPECT_TRUE(std::isnan(yaml::asDouble(n["b"], "b")));
  EXPECT_EQ(yaml::asDouble(n["c"], "c"), -INFINITY);
  expectRefusedNaming([&] { yaml::asDouble(n["d"], "speed"); }, "'speed' = 'fast'");
  expectRefusedNaming([&] { yaml::asDouble(n["e"], "list"); }, "'list' must be a number");
  EXPECT_DOUBLE_EQ(yaml::finiteDouble(n["a"], "a"), 1.5);
  expectRefusedNaming([&] { yaml::finiteDouble(n["b"], "gain"); },
                      "'gain' = '.nan' must be finite");
  expectRefusedNaming([&] { yaml::finiteDouble(n["c"], "gain"); }, "must be finite");
}

TEST(YamlUtil, BooleansAndStrings) {
  const YAML::Node n = YAML::Load("{t: true, f: false, x: maybe, s: hello, m: {k: 1}}");
  EXPECT_TRUE(yaml::asBool(n["t"], "t"));
  EXPECT_FALSE(yaml::asBool(n["f"], "f"));
  expectRefusedNaming([&] { yaml::asBool(n["x"], "enabled"); }, "'enabled' must be true or false");
  expectRefusedNaming([&] { yaml::asBool(n["m"], "enabled"); }, "'enabled'");
  EXPECT_EQ(yaml::asString(n["s"], "s"), "hello");
  expectRefusedNaming([&] { yaml::asString(n["m"], "name"); }, "'name' must be a string");
}

TEST(YamlUtil, UnknownAndMissingKeysAreNamedWithTheirSection) {
  const YAML::Node n = YAML::Load("{mass: 1, masss: 2}");
  EXPECT_NO_THROW(yaml::rejectUnknownKeys(YAML::Load("{mass: 1}"), {"mass", "x"}, "payload"));
  expectRefusedNaming(
      [&] {
        yaml::rejectUnknownKeys(n, {"mass", "x"}, "payload");
      },
      "unknown key 'masss' in 'payload'");
  expectRefusedNaming([&] { yaml::rejectUnknownKeys(YAML::Load("[1]"), {"mass"}, "payload"); },
                      "'payload' must be a map");
  EXPECT_EQ(yaml::require(n, "mass", "payload").as<int>(), 1);
  expectRefusedNaming([&] { yaml::require(n, "height", "payload"); },
                      "missing required key 'height' in 'payload'");
}

}  // namespace
}  // namespace odd
