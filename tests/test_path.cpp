// Paths (arcs and lines, closest points, tails), biarcs, the turn-then-straight path that
// reaches a goal in the drive direction, and a global planner's plan thinned and filleted
// (path.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "offset_diff_drive/path.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::fig10Path;
using test::kAngleTolerance;
using test::kG1Tolerance;
using test::kPositionTolerance;

TEST(Path, ArcsAndLinesLandWhereGeometrySays) {
  Path path(Vec2(1, 1), 0.0);
  path.append(0.5, kPi);  // quarter circle of radius 2, left
  path.append(0.0, 3.0);
  const PathPose q = path.at(kPi);
  EXPECT_NEAR(q.position.x(), 3.0, kPositionTolerance);
  EXPECT_NEAR(q.position.y(), 3.0, kPositionTolerance);
  EXPECT_NEAR(q.heading, kPi / 2, kAngleTolerance);
  const PathPose e = path.at(path.length());
  EXPECT_NEAR(e.position.y(), 6.0, kPositionTolerance);
  double gp, gh;
  path.g1Gap(&gp, &gh);
  EXPECT_LT(gp, kG1Tolerance);
  EXPECT_LT(gh, kG1Tolerance);
  EXPECT_NEAR(path.minRadius(), 2.0, 1e-12);
}

// The junction poses are what a user sends planner_node, which joins each pair by the arc from
// the first (tangent to its heading) through the second: that gives the path back.
TEST(Path, TheJunctionPosesJoinedByArcsGiveThePathBack) {
  const Path path = fig10Path();
  const std::vector<PathPose> j = path.junctions();
  ASSERT_EQ(j.size(), path.segments().size() + 1);
  EXPECT_NEAR((j.front().position - path.at(0.0).position).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR((j.back().position - path.at(path.length()).position).norm(), 0.0, kPositionTolerance);
  for (size_t i = 0; i + 1 < j.size(); ++i) {
    const std::optional<Segment> arc = Segment::arcThrough(j[i].position, j[i].heading,
                                                           j[i + 1].position);
    ASSERT_TRUE(arc.has_value()) << "junction " << i;
    const Segment& s = path.segments()[i];
    EXPECT_NEAR(arc->length, s.length, 1e-9) << "junction " << i;
    EXPECT_NEAR(arc->curvature, s.curvature, 1e-9) << "junction " << i;
    EXPECT_NEAR(wrapAngle(arc->end().heading - j[i + 1].heading), 0.0, kAngleTolerance);
  }
  EXPECT_TRUE(Path().junctions().empty());
}

TEST(Path, ClosestPointOnArcsLinesAndBeyondTheEnds) {
  const Path path = fig10Path();
  test::RandomStates rnd(4);
  for (int i = 0; i < 50; ++i) {
    const double s = rnd.uniform(0, path.length());
    const PathPose q = path.at(s);
    const double off = rnd.uniform(-0.5, 0.5);  // along the normal: closer than any radius
    double d;
    const double found = path.closest(q.position + off * unit(q.heading + kPi / 2), &d);
    EXPECT_NEAR(d, std::abs(off), 1e-9);
    EXPECT_NEAR(found, s, 1e-9);
  }
  double d;
  EXPECT_NEAR(path.closest(Vec2(-1, 0), &d), 0.0, 1e-12);
  EXPECT_NEAR(d, 1.0, 1e-12);
}

TEST(Path, TailKeepsTheGeometry) {
  const Path path = fig10Path();
  const Path t = path.tail(7.3);
  EXPECT_NEAR(t.length(), path.length() - 7.3, 1e-12);
  for (double s : {0.0, 1.0, 6.0, t.length()}) {
    EXPECT_LT((t.at(s).position - path.at(7.3 + s).position).norm(), kPositionTolerance);
  }
}

TEST(Biarc, JoinsAnyTwoPosesG1) {
  test::RandomStates rnd(17);
  int built = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec2 p0(rnd.uniform(-5, 5), rnd.uniform(-5, 5)),
        p1(rnd.uniform(-5, 5), rnd.uniform(-5, 5));
    const double h0 = rnd.uniform(-kPi, kPi), h1 = rnd.uniform(-kPi, kPi);
    const auto b = biarc(p0, h0, p1, h1);
    if (!b) continue;
    ++built;
    const PathPose e1 = b->first.end(), e2 = b->second.end();
    EXPECT_LT((b->first.start - p0).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(b->first.heading - h0)), kG1Tolerance);
    EXPECT_LT((e1.position - b->second.start).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(e1.heading - b->second.heading)), kG1Tolerance);
    EXPECT_LT((e2.position - p1).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(e2.heading - h1)), kG1Tolerance);
  }
  EXPECT_GT(built, 450);
}

// A thinned plan's legs kept straight, its corners rounded by the widest arc within the
// deviation of the corner, no tighter than the smallest radius and on at most half of a leg:
// G1, through the polyline's ends, and exactly as far from each corner as the arc's radius
// says.
TEST(FilletedPolyline, RoundsEachCornerWithinTheDeviationAndNoTighter) {
  const double deviation = 0.05, r_min = 0.56;
  // An L of 2 m legs: the widest arc within 5 cm of a right angle's corner is 0.12 m; the
  // smallest radius decides, and the arc passes r_min (sqrt(2) - 1) from the corner.
  std::string why;
  const std::optional<Path> l = filletedPolyline({{0, 0}, {2, 0}, {2, 2}}, deviation, r_min, &why);
  ASSERT_TRUE(l) << why;
  ASSERT_EQ(l->segments().size(), 3u);
  EXPECT_NEAR(l->minRadius(), r_min, 1e-12);
  EXPECT_NEAR(l->segments()[0].length, 2.0 - r_min, 1e-12);
  double gp, gh;
  l->g1Gap(&gp, &gh);
  EXPECT_LT(gp, kG1Tolerance);
  EXPECT_LT(gh, kG1Tolerance);
  EXPECT_NEAR((l->at(l->length()).position - Vec2(2, 2)).norm(), 0.0, kPositionTolerance);
  double off = 0;
  l->closest(Vec2(2, 0), &off);
  EXPECT_NEAR(off, r_min * (std::sqrt(2.0) - 1.0), 1e-9);
  // A gentle corner (10 deg): the widest arc within the deviation, wider than r_min.
  const double half = deg2rad(5.0);
  const Vec2 c(3, 0), e = c + 3.0 * unit(2 * half);
  const std::optional<Path> g = filletedPolyline({{0, 0}, c, e}, deviation, r_min, &why);
  ASSERT_TRUE(g) << why;
  const double r = deviation / (1.0 / std::cos(half) - 1.0);
  EXPECT_NEAR(g->minRadius(), r, 1e-9 * r);
  g->closest(c, &off);
  EXPECT_NEAR(off, deviation, 1e-9);
  // A short first leg is the corner's whole: the arc from its start, as wide as that allows.
  const Vec2 end = Vec2(1, 0) + 2.0 * unit(2 * half);
  const std::optional<Path> s = filletedPolyline({{0, 0}, {1, 0}, end}, 10.0, r_min, &why);
  ASSERT_TRUE(s) << why;
  ASSERT_EQ(s->segments().size(), 2u);
  EXPECT_NEAR(s->segments()[0].curvature, std::tan(half), 1e-12);  // radius 1 / tan(half)
  EXPECT_NEAR((s->at(s->length()).position - end).norm(), 0.0, kPositionTolerance);
  // Two corners on a leg of 1 m: a right angle (0.56 m of it at r_min) and 10 deg, which gives
  // up its share; every arc at r_min or wider, G1, through the last point.
  const std::vector<Vec2> zig{{0, 0}, {2, 0}, {2, 1}, Vec2(2, 1) + 2.0 * unit(kPi / 2 + 2 * half)};
  const std::optional<Path> z = filletedPolyline(zig, deviation, r_min, &why);
  ASSERT_TRUE(z) << why;
  // Line, arc, arc (the 10 deg corner takes what the right angle leaves of the leg), line.
  ASSERT_EQ(z->segments().size(), 4u);
  EXPECT_NEAR(z->segments()[2].length * std::abs(z->segments()[2].curvature), 2 * half, 1e-12);
  EXPECT_NEAR(std::tan(half) / std::abs(z->segments()[2].curvature), 1.0 - r_min, 1e-9);
  EXPECT_GE(z->minRadius(), r_min * (1 - 1e-12));
  z->g1Gap(&gp, &gh);
  EXPECT_LT(gp, kG1Tolerance);
  EXPECT_LT(gh, kG1Tolerance);
  EXPECT_NEAR((z->at(z->length()).position - zig.back()).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR(z->segments()[0].length, 2.0 - r_min, 1e-9);
  // Two points: the line. A turn back, or a corner no arc of r_min fits: none, and why.
  EXPECT_EQ(filletedPolyline({{0, 0}, {0, -1}}, deviation, r_min, &why)->segments().size(), 1u);
  EXPECT_FALSE(filletedPolyline({{0, 0}, {1, 0}, {0, 0.001}}, deviation, r_min, &why));
  EXPECT_NE(why.find("turns back"), std::string::npos) << why;
  EXPECT_FALSE(filletedPolyline({{0, 0}, {5, 0}, {5, 0.5}}, deviation, r_min, &why));
  EXPECT_NE(why.find("shorter than arcs of the smallest radius"), std::string::npos) << why;
  EXPECT_NE(why.find("(5, 0)"), std::string::npos) << why;
  EXPECT_THROW(filletedPolyline({{0, 0}}, deviation, r_min, &why), std::invalid_argument);
}

// Thinning a polyline to within a tolerance (Douglas-Peucker): every point left out lies within
// it of the chord that replaced it, the ends stay, and a grid's plan becomes its corners.
TEST(ThinPolyline, KeepsTheCornersAndLeavesNoPointFartherThanTheTolerance) {
  // A 5 cm grid's staircase along the diagonal (3.5 cm off it), then along +y: one corner.
  std::vector<Vec2> stairs{{0, 0}};
  for (int k = 0; k < 40; ++k)
    stairs.push_back(stairs.back() + (k % 2 ? Vec2(0, 0.05) : Vec2(0.05, 0)));
  const size_t corner = stairs.size() - 1;
  for (int k = 0; k < 20; ++k) stairs.push_back(stairs.back() + Vec2(0, 0.05));
  const std::vector<size_t> kept = thinPolyline(stairs, 0.05);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_EQ(kept[0], 0u);
  EXPECT_LE(std::max(kept[1], corner) - std::min(kept[1], corner), 1u);  // at the corner's step
  EXPECT_EQ(kept[2], stairs.size() - 1);
  EXPECT_GT(thinPolyline(stairs, 0.03).size(), 20u);  // finer than the stairs: kept
  // By the distance to the chord as a segment: a last cell beyond the goal is 2.5 cm off it.
  const std::vector<Vec2> hook{{0, 0}, {1, 0}, {2, 0}, {1.98, 0.015}};
  EXPECT_EQ(thinPolyline(hook, 0.03), (std::vector<size_t>{0, 3}));
  EXPECT_EQ(thinPolyline(hook, 0.02), (std::vector<size_t>{0, 2, 3}));
  // Random walks: each point left out within the tolerance of its chord.
  test::RandomStates rnd(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vec2> walk{{0, 0}};
    for (int k = 0; k < 60; ++k)
      walk.push_back(walk.back() + Vec2(rnd.uniform(-0.1, 0.1), rnd.uniform(-0.1, 0.1)));
    const double tol = rnd.uniform(0.005, 0.2);
    const std::vector<size_t> w = thinPolyline(walk, tol);
    for (size_t j = 0; j + 1 < w.size(); ++j) {
      const Vec2 a = walk[w[j]], ab = walk[w[j + 1]] - a;
      for (size_t i = w[j] + 1; i < w[j + 1]; ++i) {
        const double u = std::clamp((walk[i] - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        EXPECT_LE((walk[i] - (a + u * ab)).norm(), tol + 1e-12) << trial << " " << i;
      }
    }
  }
  EXPECT_TRUE(thinPolyline({}, 0.03).empty());
  EXPECT_EQ(thinPolyline({{1, 1}}, 0.03), (std::vector<size_t>{0}));
}

// Turn then straight: from any pose to any point, G1, starting along the heading, arcs of the
// radius asked for, ending at the point heading straight for it; never longer than the other
// side's path (checked by mirroring the problem), and a point straight ahead is a line.
TEST(TurnThenStraight, ReachesAnyPointG1OnTheShorterSide) {
  test::RandomStates rnd(23);
  for (int i = 0; i < 500; ++i) {
    const Vec2 p0(rnd.uniform(-5, 5), rnd.uniform(-5, 5)),
        p1(rnd.uniform(-5, 5), rnd.uniform(-5, 5));
    const double h0 = rnd.uniform(-kPi, kPi), r = rnd.uniform(0.1, 2.0);
    const std::optional<Path> path = turnThenStraight(p0, h0, r, p1);
    ASSERT_TRUE(path) << i;
    EXPECT_LT((path->at(0).position - p0).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(path->at(0).heading - h0)), kG1Tolerance);
    const PathPose end = path->at(path->length());
    EXPECT_LT((end.position - p1).norm(), 1e-9) << i;
    double gap_p, gap_h;
    path->g1Gap(&gap_p, &gap_h);
    EXPECT_LT(gap_p, kG1Tolerance);
    EXPECT_LT(gap_h, kG1Tolerance);
    EXPECT_GE(path->minRadius(), r * (1 - 1e-12));
    ASSERT_LE(path->segments().size(), 2u);
    EXPECT_EQ(path->segments().back().curvature, 0.0);  // it arrives straight
    // The chord from the end of the arc points at p1, so the straight part is the last.
    const Segment& arc = path->segments().front();
    if (path->segments().size() == 2) {
      EXPECT_NEAR(std::abs(arc.curvature), 1.0 / r, 1e-12);
      // Each side, found by hand: the path is never longer than either feasible one.
      for (const double side : {1.0, -1.0}) {
        const Vec2 centre = p0 + side * r * perp(unit(h0));
        const double dc = (p1 - centre).norm();
        if (dc <= r) continue;
        const double bearing = std::atan2(p1.y() - centre.y(), p1.x() - centre.x());
        const double start = std::atan2(p0.y() - centre.y(), p0.x() - centre.x());
        double sweep = side * (bearing - side * std::acos(r / dc) - start);
        sweep = std::fmod(std::fmod(sweep, 2 * kPi) + 2 * kPi, 2 * kPi);
        EXPECT_LE(path->length(), r * sweep + std::sqrt(dc * dc - r * r) + 1e-9);
      }
    }
  }
  const std::optional<Path> ahead = turnThenStraight(Vec2(1, 1), kPi / 2, 0.5, Vec2(1, 4));
  ASSERT_TRUE(ahead);
  ASSERT_EQ(ahead->segments().size(), 1u);
  EXPECT_NEAR(ahead->length(), 3.0, 1e-12);
  // Right behind: a U-turn of radius r, then straight back past the start.
  const std::optional<Path> behind = turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(-3, 0));
  ASSERT_TRUE(behind);
  EXPECT_GT(behind->length(), 3.0);
  // One side asked for: a point just left of the line behind is reached turning right too,
  // the long way round (the planner's aim for strategy B keeps to one side); a point inside
  // that side's circle is not reached at all.
  const Vec2 left_behind(-3, 0.01);
  const std::optional<Path> right = turnThenStraight(Vec2(0, 0), 0.0, 0.5, left_behind, -1);
  const std::optional<Path> shortest = turnThenStraight(Vec2(0, 0), 0.0, 0.5, left_behind);
  ASSERT_TRUE(right && shortest);
  EXPECT_LT(right->segments().front().curvature, 0.0);
  EXPECT_GT(shortest->segments().front().curvature, 0.0);
  EXPECT_LT((right->at(right->length()).position - left_behind).norm(), 1e-9);
  EXPECT_GT(right->length(), shortest->length());
  EXPECT_EQ(turnThenStraight(Vec2(0, 0), 0.0, 0.5, left_behind, 1)->length(), shortest->length());
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(0.2, 0.3), 1));  // in the left circle
  EXPECT_TRUE(turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(0.2, 0.3), -1));
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(0, 0)));
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), 0.0, 0.0, Vec2(1, 0)));
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), std::nan(""), 0.5, Vec2(1, 0)));
}

}  // namespace
}  // namespace odd
