// Parameter loading: the shipped sets load, and every kind of bad file fails naming the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "offset_diff_drive/params.h"
#include "test_fixtures.h"

namespace odd {
namespace {

class BadParams : public ::testing::Test {
 protected:
  // Writes otbot1.yaml with `line` replacing the line that starts with `key:` (or appended).
  std::string write(const std::string& key, const std::string& line) {
    std::ifstream in(test::sourcePath("config/params/otbot1.yaml"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::regex re("(^|\\n)" + key + ":[^\\n]*");
    if (std::regex_search(text, re)) {
      text = std::regex_replace(text, re, "$1" + line);
    } else {
      text += "\n" + line + "\n";
    }
    path_ = (std::filesystem::temp_directory_path() / ("odd_params_" + key + ".yaml")).string();
    std::ofstream(path_) << text;
    return path_;
  }
  void TearDown() override { std::remove(path_.c_str()); }

  // Loads and returns the error message (empty if it loaded).
  std::string error(const std::string& key, const std::string& line) {
    try {
      loadParams(write(key, line));
    } catch (const config::Error& e) {
      return e.what();
    }
    return "";
  }

  std::string path_;
};

TEST(Params, ShippedSetsLoadWithDesignValues) {
  const RobotParams o = test::otbot1();
  EXPECT_EQ(o.name, "otbot1");
  EXPECT_DOUBLE_EQ(o.R, 0.10);
  EXPECT_DOUBLE_EQ(o.d1, 0.25);
  EXPECT_DOUBLE_EQ(o.d2, 0.40);
  EXPECT_DOUBLE_EQ(o.m_b, 105.0);
  EXPECT_DOUBLE_EQ(o.I_p, 2.22223);
  // [kg] docs/design.md#parameter-sets says "about 131", the paper "around 130".
  EXPECT_NEAR(o.totalMass(), 131.0, 2.5);
  const RobotParams m = test::moby();
  EXPECT_DOUBLE_EQ(m.d1, 0.145);
  EXPECT_DOUBLE_EQ(m.m_b, o.m_b);
}

TEST_F(BadParams, NegativeValueNamesKeyAndValue) {
  const std::string e = error("d1", "d1: -0.2");
  EXPECT_NE(e.find("'d1'"), std::string::npos) << e;
  EXPECT_NE(e.find("-0.2"), std::string::npos) << e;
}

TEST_F(BadParams, NanAndInfinityAreRejected) {
  EXPECT_NE(error("m_b", "m_b: .nan").find("'m_b'"), std::string::npos);
  EXPECT_NE(error("x_g", "x_g: .inf").find("'x_g'"), std::string::npos);
}

TEST_F(BadParams, ZeroMassAndNegativeInertiaAreRejected) {
  EXPECT_NE(error("m_w", "m_w: 0").find("'m_w'"), std::string::npos);
  EXPECT_NE(error("I_b", "I_b: -1.0").find("'I_b'"), std::string::npos);
}

TEST_F(BadParams, NonNumericIsRejected) {
  const std::string e = error("R", "R: ten");
  EXPECT_NE(e.find("'R'"), std::string::npos) << e;
  EXPECT_NE(e.find("ten"), std::string::npos) << e;
}

TEST_F(BadParams, MissingRequiredKeyIsNamed) {
  const std::string e = error("d2", "# d2 removed");
  EXPECT_NE(e.find("missing required key 'd2'"), std::string::npos) << e;
}

TEST_F(BadParams, UnknownKeyIsNamed) {
  const std::string e = error("d11", "d11: 0.3");
  EXPECT_NE(e.find("unknown key 'd11'"), std::string::npos) << e;
}

TEST_F(BadParams, InconsistentCasterGeometryIsRejected) {
  const std::string e = error("d3", "d3: 0.5");
  EXPECT_NE(e.find("d3 < d4"), std::string::npos) << e;
}

TEST(Params, MissingFileAndBadSyntaxAreReported) {
  try {
    loadParams("/nonexistent/robot.yaml");
    FAIL();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.yaml"), std::string::npos);
  }
  const std::string path =
      (std::filesystem::temp_directory_path() / "odd_bad_syntax.yaml").string();
  std::ofstream(path) << "R: [0.1\n";
  EXPECT_THROW(loadParams(path), config::Error);
  std::remove(path.c_str());
}

TEST(Params, ValidateCatchesProgrammaticErrors) {
  RobotParams p = test::otbot1();
  p.d2 = std::nan("");
  EXPECT_THROW(p.validate(), config::Error);
}

}  // namespace
}  // namespace odd
