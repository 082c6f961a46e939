// The dynamic limiter (drive/dynamic_limiter.h): the identity far from the bounds; on random
// states and commands the demand after limiting, predicted anew, keeps every bound, the step's
// direction is kept to 1e-9 and the scale is the largest that keeps them; the speed as the cause
// (slowing); a robot loaded beyond the margin at rest; refused settings and input (the demand
// itself: test_demand.cpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>  // cross
#include <cmath>

#include "offset_diff_drive/config/error.h"
#include "offset_diff_drive/drive/dynamic_limiter.h"
#include "offset_diff_drive/output.h"
#include "offset_diff_drive/physics/ode_plant.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

using test::RandomStates;

constexpr double kDt = 0.004;  // [s]

DynamicBounds on() {
  DynamicBounds b;
  b.enabled = true;
  return b;
}

const Vector3 kAccel(20, 20, 10);  // [rad/s^2] the axes' accelerations

// The static margin where the robot comes to rest holding `rates` for a period, then braking
// along the ramp that keeps the direction at `braking`: it lasts the slowest axis' time, the
// coordinates moving at half their rates meanwhile.
double stopMargin(const RobotParams& p, const Configuration& c, const Vector3& rates,
                  const Vector3& braking) {
  const double t = rates.cwiseAbs().cwiseQuotient(braking).maxCoeff();
  Configuration end = c;
  end.q += (kDt + 0.5 * t) * ratesFromAxes(p, c, rates);
  return tipoverMargin(p, end);
}

// Which bounds a demand crosses, with a tolerance for rounding; with rates, also the margin
// where braking from them ends.
::testing::AssertionResult keeps(const RobotParams& p, const Configuration& c,
                                 const DynamicDemand& d, const DynamicBounds& b,
                                 const Vector3* rates = nullptr, const Vector3* braking = nullptr) {
  const double margin = std::min(b.margin, tipoverMargin(p, c) - 1e-9);
  if (rates && stopMargin(p, c, *rates, *braking) < margin - 1e-9) {
    return ::testing::AssertionFailure() << "margin at rest "
                                         << stopMargin(p, c, *rates, *braking);
  }
  const Vector3 t_max = b.torque_fraction * Vector3(p.wheel_torque_max, p.wheel_torque_max,
                                                    p.platform_torque_max);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d.torque[i]) > t_max[i] * (1 + 1e-9)) {
      return ::testing::AssertionFailure() << "torque " << i << ": " << d.torque[i];
    }
  }
  if (d.traction_use_max > b.traction_use + 1e-9) {
    return ::testing::AssertionFailure() << "traction use " << d.traction_use_max;
  }
  if (d.margin < margin - 1e-9) return ::testing::AssertionFailure() << "margin " << d.margin;
  return ::testing::AssertionSuccess();
}

TEST(DynamicLimiter, IsTheIdentityFarFromTheBounds) {
  const RobotParams p = test::otbot1();
  const Configuration c = Configuration::fromPose(1, 2, 0.3, 0.3, -kPi / 2);
  const Vector3 previous(3.0, 3.2, 0.1), limited(3.02, 3.22, 0.1);  // 5 rad/s^2
  const DynamicLimited d = limitDynamics(p, c, previous, limited, Vector3(20, 20, 10), kDt, on());
  EXPECT_FALSE(d.limited);
  EXPECT_FALSE(d.slowing);
  EXPECT_EQ(d.acting, Bound::kNone);
  EXPECT_EQ(d.scale, 1.0);
  EXPECT_EQ(d.rates, limited);  // the same numbers
  EXPECT_TRUE(keeps(p, c, d.demand, on()));
}

// Off (dynamic_limits false), the same prediction for chassis_state and nothing limited, where on
// it would slow down.
TEST(DynamicLimiter, OffItOnlyPredicts) {
  const RobotParams p = test::otbot1Loaded();
  const Configuration c = Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2);
  const Vector3 previous(0.0, 0.0, 8.0), next(0.0, 0.0, 8.04);
  ASSERT_TRUE(limitDynamics(p, c, previous, next, kAccel, kDt, on()).slowing);
  const DynamicLimited d = limitDynamics(p, c, previous, next, kAccel, kDt, DynamicBounds{});
  EXPECT_FALSE(d.limited);
  EXPECT_EQ(d.rates, next);
  const DynamicDemand demand = predictDemand(p, c, previous, (next - previous) / kDt);
  EXPECT_NEAR(d.demand.margin, demand.margin, 1e-12);
  EXPECT_LT((d.demand.torque - demand.torque).norm(), 1e-9);
  const Vector3 braking = brakingDeceleration(p, c, previous, next, kAccel, DynamicBounds{});
  EXPECT_NEAR(d.stop_margin, stopMargin(p, c, next, braking), 1e-12);
}

TEST(DynamicLimiter, RandomCommandsKeepEveryBoundAndTheDirection) {
  const RobotParams p = test::otbot1Loaded();
  const DynamicBounds b = on();
  RandomStates rnd(11);
  int limited = 0, slowing = 0, tight = 0;
  for (int n = 0; n < 2000; ++n) {
    const Configuration c = rnd.configuration();
    // Along one direction, as the kinematic limiter hands them over: previous and the step's
    // target are multiples of the same desired rates.
    const Vector3 dir = rnd.vector3(1.0).normalized();
    const double speed = rnd.uniform(0.0, 15.0);
    const Vector3 previous = speed * dir;
    const Vector3 target = (speed + rnd.uniform(-3.0, 3.0)) * dir;  // up to 750 rad/s^2
    const DynamicLimited d = limitDynamics(p, c, previous, target, Vector3(20, 20, 10), kDt, b);
    const double along = d.rates.dot(dir);
    EXPECT_LT((d.rates - along * dir).norm(), 1e-9 * (1.0 + d.rates.norm())) << n;
    if (!d.limited) {
      EXPECT_EQ(d.rates, target);
      continue;
    }
    ++limited;
    if (d.slowing) {
      ++slowing;
      EXPECT_LT(std::abs(along), speed + 1e-12) << n;
      continue;
    }
    // The demand predicted anew from the rates returned.
    const DynamicDemand again = predictDemand(p, c, previous, (d.rates - previous) / kDt);
    const Vector3 braking = brakingDeceleration(p, c, previous, target, kAccel, b);
    EXPECT_TRUE(keeps(p, c, again, b, &d.rates, &braking)) << n << ": " << toString(d.acting);
    EXPECT_NEAR(d.stop_margin, stopMargin(p, c, d.rates, braking), 1e-12);
    EXPECT_NEAR(again.margin, d.demand.margin, 1e-9);
    EXPECT_GE(d.scale, 0.0);
    EXPECT_LT(d.scale, 1.0);
    // The largest such scale: a little more crosses a bound.
    const Vector3 more = previous + (d.scale + 1e-5) * (target - previous);
    if (!keeps(p, c, predictDemand(p, c, previous, (more - previous) / kDt), b, &more, &braking)) {
      ++tight;
    }
  }
  EXPECT_GT(limited, 200) << "the states must reach the bounds often";
  EXPECT_GT(slowing, 5) << "and sometimes beyond them at speed alone";
  EXPECT_EQ(tight, limited - slowing) << "each scale is the largest that keeps the bounds";
}

// A random configuration, and a direction and speed [rad/s] of the axis rates along which the
// kinematic limiter hands a step over.
struct RayState {
  Configuration c;
  Vector3 dir;
  double speed;
};
RayState rayState(RandomStates& rnd, double speed_max) {
  const Configuration c = rnd.configuration();
  const Vector3 dir = rnd.vector3(1.0).normalized();
  return {c, dir, rnd.uniform(0.0, speed_max)};
}

// With a look-ahead (drive_node's, while its kinematic limits hold the axes back), a speed whose
// demand crosses a bound where holding it leads is slowed before it crosses here. On random
// states: the limiter slows for the look-ahead (`ahead`) only where holding keeps the bounds now
// and the demand of holding at the configuration reached, predicted anew, crosses one; it then
// keeps every bound now and lessens the speed along the step's ray; where that demand keeps the
// bounds the result is the one without the look-ahead, to the bit.
TEST(DynamicLimiter, TheLookAheadSlowsWhereHoldingCrossesSoon) {
  const RobotParams p = test::otbot1Loaded();
  const DynamicBounds b = on();
  constexpr double kAhead = 0.04;  // [s]
  RandomStates rnd(13);
  int ahead = 0, unchanged = 0;
  for (int n = 0; n < 2000; ++n) {
    const auto [c, dir, speed] = rayState(rnd, 15.0);
    const Vector3 previous = speed * dir;
    const Vector3 target = speed * rnd.uniform(0.98, 1.02) * dir;
    const DynamicLimited without = limitDynamics(p, c, previous, target, kAccel, kDt, b);
    const DynamicLimited d = limitDynamics(p, c, previous, target, kAccel, kDt, b, kAhead);
    Configuration later = c;
    later.q += kAhead * ratesFromAxes(p, c, previous);
    const bool crosses_later =
        !keeps(p, later, predictDemand(p, later, previous, Vector3::Zero()), b);
    const bool holding_keeps = keeps(p, c, predictDemand(p, c, previous, Vector3::Zero()), b);
    if (d.ahead) {
      ++ahead;
      EXPECT_TRUE(crosses_later && holding_keeps) << n;
      EXPECT_TRUE(d.slowing && d.limited) << n;
      EXPECT_TRUE(keeps(p, c, predictDemand(p, c, previous, (d.rates - previous) / kDt), b)) << n;
      EXPECT_LE(d.rates.norm(), previous.norm() * (1 + 1e-12)) << n;
      EXPECT_LT((d.rates - d.rates.dot(dir) * dir).norm(), 1e-9 * (1.0 + d.rates.norm())) << n;
    } else if (!crosses_later) {
      ++unchanged;
      EXPECT_EQ(d.rates, without.rates) << n;
      EXPECT_EQ(d.limited, without.limited) << n;
    } else if (holding_keeps && speed > 0.0) {
      // Crossing later but not now: slowing for the margin at rest instead.
      EXPECT_TRUE(d.slowing) << n;
      EXPECT_EQ(d.acting, Bound::kTipover) << n;
    }
  }
  EXPECT_GT(ahead, 20) << "the states must reach the bounds ahead often";
  EXPECT_GT(unchanged, 1000);
  const Vector3 previous = 5.0 * Vector3::UnitX();
  EXPECT_THROW(limitDynamics(p, rnd.configuration(), previous, previous, kAccel, kDt, b, -1e-3),
               std::invalid_argument);
}

// With the PLC's feedback, the step is also held to what its loops will do with it: the
// measured torques plus kp times the step, through the forward dynamics (here the null-space
// form, axisAccelerations, not the prediction's inverse). On random states and measured
// torques: where holding the command keeps the bounds under the loops, the returned step's
// response keeps them too, the scale is at most the one without feedback and the direction is
// kept; often the loops decide.
TEST(DynamicLimiter, TheLoopsResponseToTheStepKeepsTheBounds) {
  const RobotParams p = test::otbot1Loaded();
  const DynamicBounds b = on();
  const Vector3 kp(p.wheel_kp, p.wheel_kp, p.platform_kp);
  RandomStates rnd(14);
  int decided = 0, checked = 0;
  for (int n = 0; n < 6000; ++n) {
    const auto [c, dir, speed] = rayState(rnd, 10.0);
    const Vector3 previous = speed * dir;
    const Vector3 target = (speed + rnd.uniform(-0.1, 0.1)) * dir;  // up to 25 rad/s^2
    // The loops catching up: the torques of a random acceleration where the robot is.
    DriveFeedback fb;
    fb.torque = predictDemand(p, c, previous, rnd.vector3(15.0)).torque;
    const DynamicLimited without = limitDynamics(p, c, previous, target, kAccel, kDt, b);
    const DynamicLimited d = limitDynamics(p, c, previous, target, kAccel, kDt, b, 0.0, &fb);
    EXPECT_LT((d.rates - d.rates.dot(dir) * dir).norm(), 1e-9 * (1.0 + d.rates.norm())) << n;
    if (d.slowing || without.slowing) continue;
    const Vector8 q_ext = jointFriction(p, ratesFromAxes(p, c, previous));
    auto response = [&](const Vector3& rates) {
      const Vector3 u = fb.torque + kp.cwiseProduct(rates - previous);
      return predictDemand(p, c, previous, axisAccelerations(p, c, previous, u, q_ext));
    };
    if (!keeps(p, c, response(previous), b)) continue;  // beyond what one step can change
    ++checked;
    EXPECT_TRUE(keeps(p, c, response(d.rates), b)) << n;
    EXPECT_TRUE(keeps(p, c, predictDemand(p, c, previous, (d.rates - previous) / kDt), b)) << n;
    EXPECT_LE(d.scale, without.scale + 1e-12) << n;
    if (d.scale < without.scale - 1e-6) ++decided;
  }
  EXPECT_GT(checked, 800);
  EXPECT_GT(decided, 15) << "the loops' response must decide often";
  DriveFeedback bad;
  bad.torque = Vector3(0.0, std::nan(""), 0.0);
  EXPECT_THROW(limitDynamics(p, Configuration(), Vector3::Zero(), Vector3::Zero(), kAccel, kDt, b,
                             0.0, &bad),
               std::invalid_argument);
}

// While the kinematic limiter turns towards a new direction, previous and limited are not on one
// ray: the step between them is scaled, never turned, and the bounds are kept.
TEST(DynamicLimiter, AStepBetweenTwoDirectionsIsScaledNotTurned) {
  const RobotParams p = test::otbot1Loaded();
  const DynamicBounds b = on();
  RandomStates rnd(12);
  int limited = 0;
  for (int n = 0; n < 1000; ++n) {
    const Configuration c = rnd.configuration();
    const Vector3 previous = rnd.vector3(12.0);
    const Vector3 target = previous + rnd.vector3(3.0);  // any direction, up to 750 rad/s^2
    const DynamicLimited d = limitDynamics(p, c, previous, target, kAccel, kDt, b);
    if (!d.limited || d.slowing) continue;
    ++limited;
    const Vector3 step = target - previous, taken = d.rates - previous;
    EXPECT_LT((taken - d.scale * step).norm(), 1e-9 * (1.0 + step.norm())) << n;
    EXPECT_LT(taken.cross(step).norm(), 1e-9 * (1.0 + step.squaredNorm())) << n;
    const Vector3 braking = brakingDeceleration(p, c, previous, target, kAccel, b);
    EXPECT_TRUE(keeps(p, c, predictDemand(p, c, previous, taken / kDt), b, &d.rates, &braking))
        << n;
  }
  EXPECT_GT(limited, 100);
}

TEST(DynamicLimiter, TheSpeedAsTheCauseSlowsAlongTheDirection) {
  RobotParams p = test::otbot1Loaded();
  p.wheel_torque_max = p.platform_torque_max = 1000.0;  // [N m]: the support decides
  const Configuration c = Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2);
  // The platform spinning fast with the payload high and off its axis: its centripetal force
  // alone moves the zero-moment point outside the support.
  const Vector3 previous(0.0, 0.0, 8.0);
  const DynamicDemand hold = predictDemand(p, c, previous, Vector3::Zero());
  ASSERT_LT(hold.margin, 0.02);
  const DynamicLimited d =
      limitDynamics(p, c, previous, previous, Vector3(20, 20, 10), kDt, on());
  EXPECT_TRUE(d.limited);
  EXPECT_TRUE(d.slowing);
  EXPECT_EQ(d.acting, Bound::kTipover);
  EXPECT_NEAR(d.rates[2], 8.0 - 10.0 * kDt, 1e-12);  // down at the platform's 10 rad/s^2
  EXPECT_NEAR(d.rates[0], 0.0, 1e-12);
}

// Slowing down goes the way the command now asks (the kinematic limiter's rates), not on along
// the present rates: their time to rest at the braking deceleration, one period shorter. Where
// the command itself slows faster, it passes. (The uncompensated reversal's swing: braking
// along the present rates kept the robot on their circle, and the wheels slid 3 times as far.)
// The step is at most the axes' accel_max (the runner's commands have no acceleration limits).
TEST(DynamicLimiter, SlowingFollowsTheCommandsDirection) {
  RobotParams p = test::otbot1Loaded();
  p.wheel_torque_max = p.platform_torque_max = 1000.0;  // [N m]: the support decides
  const Configuration c = Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2);
  const Vector3 previous(0.0, 0.0, 8.0);   // holding crosses the margin (the test above)
  const Vector3 turning(0.05, 0.07, 8.0);  // the command turns towards driving as well
  const Vector3 braking = brakingDeceleration(p, c, previous, previous, kAccel, on());
  const DynamicLimited d = limitDynamics(p, c, previous, turning, kAccel, kDt, on());
  ASSERT_TRUE(d.slowing);
  const double along = d.rates.dot(turning) / turning.squaredNorm();
  EXPECT_LT((d.rates - along * turning).norm(), 1e-12) << d.rates.transpose();
  const double t_rest = (previous.cwiseAbs().cwiseQuotient(braking)).maxCoeff();
  EXPECT_NEAR(d.rates.cwiseAbs().cwiseQuotient(braking).maxCoeff(), t_rest - kDt, 1e-12);
  EXPECT_LT(along, 1.0);
  // A turn beyond the axes' acceleration is taken at it, along the step.
  const Vector3 sharp(1.0, 1.4, 8.0);
  const DynamicLimited e = limitDynamics(p, c, previous, sharp, kAccel, kDt, on());
  ASSERT_TRUE(e.slowing);
  EXPECT_NEAR((e.rates - previous).cwiseAbs().cwiseQuotient(kAccel * kDt).maxCoeff(), 1.0, 1e-12);
  // With the motors' own limits the payload brakes at less than accel_max: a command that comes
  // down faster than that (within accel_max) is the rates themselves.
  const RobotParams q = test::otbot1Loaded();
  const Vector3 slow = brakingDeceleration(q, c, previous, previous, kAccel, on());
  ASSERT_LT(slow[2], 0.9 * kAccel[2]);
  const Vector3 stopping = previous - 0.95 * kAccel[2] * kDt * Vector3::UnitZ();
  const DynamicLimited s = limitDynamics(q, c, previous, stopping, kAccel, kDt, on());
  ASSERT_TRUE(s.slowing);
  EXPECT_EQ(s.rates, stopping);
}

// The same with the motors' own limits: they cannot brake the payload at the platform's
// 10 rad/s^2, and the command comes down only as fast as they can (a faster one would leave the
// platform turning on past it), their torques predicted within the bound.
TEST(DynamicLimiter, SlowingComesDownAtWhatTheMotorsCanBrake) {
  const RobotParams p = test::otbot1Loaded();
  const Configuration c = Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2);
  const Vector3 previous(0.0, 0.0, 8.0);
  ASSERT_LT(predictDemand(p, c, previous, Vector3::Zero()).margin, 0.02);
  const Vector3 braking = brakingDeceleration(p, c, previous, previous, kAccel, on());
  ASSERT_LT(braking[2], 0.9 * kAccel[2]) << "the payload must be more than the motor can brake";
  EXPECT_NEAR(braking[0] / kAccel[0], braking[2] / kAccel[2], 1e-12) << "one share for all axes";
  const DynamicLimited d = limitDynamics(p, c, previous, previous, kAccel, kDt, on());
  ASSERT_TRUE(d.slowing);
  EXPECT_NEAR(d.rates[2], 8.0 - braking[2] * kDt, 1e-12);
  EXPECT_LE(std::abs(d.demand.torque[2]), on().torqueMax(p)[2] * (1 + 1e-9));
  // The platform's torque is what binds: braking any faster would cross it.
  const Vector3 faster = previous - 1.01 * braking[2] * kDt * Vector3::UnitZ();
  EXPECT_GT(std::abs(predictDemand(p, c, previous, (faster - previous) / kDt).torque[2]),
            on().torqueMax(p)[2]);
}

TEST(DynamicLimiter, ARobotLoadedBeyondTheMarginAtRestMayMoveWhereThatDoesNotLessenIt) {
  RobotParams p = test::otbot1();
  p.payload_mass = 80.0;
  p.payload_x = 0.0;
  p.payload_y = 0.0;
  const Configuration c = Configuration::fromPose(0, 0, 0, 0, -kPi / 2);
  DynamicBounds b = on();
  b.margin = tipoverMargin(p, c) + 0.05;  // beyond what the robot has at rest
  const Vector3 zero = Vector3::Zero();
  const DynamicLimited d = limitDynamics(p, c, zero, Vector3(0.0, 0.0, 0.01), Vector3(20, 20, 10),
                                         kDt, b);
  EXPECT_FALSE(d.slowing);
  EXPECT_FALSE(d.limited) << "a slow platform turn does not move the zero-moment point: "
                          << toString(d.acting) << ", margin " << d.demand.margin << " for "
                          << tipoverMargin(p, c) << ", traction use " << d.demand.traction_use_max
                          << ", torques " << d.demand.torque.transpose();
  EXPECT_GT(d.rates[2], 0.0);
}

// A heavy payload far off the platform's axis, the platform commanded to turn on and on: the
// payload swings towards an edge of the support. Without the limiter the margin goes negative
// (a wheel lifts); with it, braking is started in time and the platform stops with the margin
// kept, and stays stopped while the command still asks to turn.
TEST(DynamicLimiter, APayloadTurnedTowardsAnEdgeStopsBeforeTheMargin) {
  RobotParams p = test::otbot1();
  p.payload_mass = 120.0;  // [kg]
  p.payload_x = 0.45;      // [m]
  p.payload_y = 0.0;
  p.h_payload = 0.45;
  // Start where the margin is largest, turning towards where it is smallest.
  double best = -1e9, worst = 1e9, phi_best = 0, phi_worst = 0;
  for (int k = 0; k < 360; ++k) {
    const double phi = deg2rad(k);
    const double m = tipoverMargin(p, Configuration::fromPose(0, 0, phi, 0.0, -kPi / 2));
    if (m > best) best = m, phi_best = phi;
    if (m < worst) worst = m, phi_worst = phi;
  }
  ASSERT_LT(worst, 0.0) << "the payload must be able to tip the robot";
  ASSERT_GT(best, 0.05);
  const double turn = std::remainder(phi_worst - phi_best, 2 * kPi) > 0 ? 1.0 : -1.0;
  const Vector3 desired(0.0, 0.0, 2.0 * turn), accel(20, 20, 10);
  auto run = [&](bool limiter, double* min_margin, Vector3* last) {
    Configuration c = Configuration::fromPose(0, 0, phi_best, 0.0, -kPi / 2);
    Vector3 rates = Vector3::Zero();
    DynamicBounds b = on();
    *min_margin = tipoverMargin(p, c);
    for (int n = 0; n < 1500; ++n) {  // 6 s
      const Vector3 kin = limitAxisAcceleration(desired, rates, accel, kDt).rates;
      const Vector3 next = limiter ? limitDynamics(p, c, rates, kin, accel, kDt, b).rates : kin;
      c.q += kDt * ratesFromAxes(p, c, 0.5 * (rates + next));
      rates = next;
      *min_margin = std::min(*min_margin, tipoverMargin(p, c));
    }
    *last = rates;
  };
  double off_margin, on_margin;
  Vector3 off_rates, on_rates;
  run(false, &off_margin, &off_rates);
  run(true, &on_margin, &on_rates);
  EXPECT_LT(off_margin, 0.0) << "without the limiter the payload tips the robot";
  EXPECT_GE(on_margin, 0.02 - 2e-3) << "with it the margin is kept (to the ramp's discreteness)";
  // Stopped, to the nanometre of margin a period that rounding is allowed (about 1e-6 rad/s).
  EXPECT_LT(on_rates.norm(), 1e-5) << "and the platform has stopped";
}

// payload_turn in the ODE robot with the limiter as the runner's filter: no contact lifts and
// the static margin stays positive, where without it a wheel lifts (test_ode_robot). The
// limiter assumes the axes follow the command: with the platform loop's unloaded gains
// (damping 0.17 at 3.4 rad/s with the payload's 26.5 kg m^2) the platform runs on past the stop
// it is commanded and a wheel lifts all the same.
TEST(DynamicLimiter, InTheOdeRobotThePayloadTurnKeepsItsWheelsOnTheFloor) {
  const Scenario sc = loadScenario(test::sourcePath("config/scenarios/payload_turn.yaml"));
  ASSERT_TRUE(sc.payload && sc.payload->retune_platform_loop);
  auto lifted = [](const SimulationResult& r) {
    int n = 0;
    for (const Sample& s : r.samples) n += s.lifted[0] || s.lifted[1] || s.lifted[2];
    return n;
  };
  const RobotParams p = sc.robot();
  const SimulationResult r =
      simulate(sc, p, physics::odePlantFactory(), runnerFilter(p, DynamicBounds{}, kAccel));
  EXPECT_GT(r.summary.rate_limited_steps, 1000);
  EXPECT_EQ(lifted(r), 0);
  EXPECT_GT(r.summary.min_tipover_margin, 0.0);
  Scenario unloaded_loop = sc;
  unloaded_loop.payload->retune_platform_loop = false;
  const RobotParams q = unloaded_loop.robot();
  ASSERT_EQ(q.platform_kp, loadParams(sc.params_path).platform_kp);
  const SimulationResult u = simulate(unloaded_loop, q, physics::odePlantFactory(),
                                      runnerFilter(q, DynamicBounds{}, kAccel));
  EXPECT_GT(lifted(u), 100);
}

// The limiter in the scenario runner (oddrive simulate --dynamic-limits): the identity where it
// does not act, and where it does, the inverse model's own torques keep its bound.
TEST(DynamicLimiter, InTheRunnerItIsTheIdentityWhereItDoesNotAct) {
  const Scenario sc = loadScenario(test::sourcePath("config/scenarios/reversal_uncompensated.yaml"));
  const RobotParams p = loadParams(sc.params_path);
  const SimulationResult plain = simulate(sc, p);
  const SimulationResult limited =
      simulate(sc, p, {}, runnerFilter(p, DynamicBounds{}, Vector3(20.0, 20.0, 10.0)));
  // The paper's motion asks 12.6 N m of 36 and a traction use of 0.37 of 0.8.
  EXPECT_EQ(limited.summary.rate_limited_steps, 0);
  EXPECT_EQ(summaryJson(sc, p, limited.summary), summaryJson(sc, p, plain.summary));
}

TEST(DynamicLimiter, InTheRunnerTheInverseModelsTorquesKeepItsBound) {
  const Scenario sc = loadScenario(test::sourcePath("config/scenarios/reversal_compensated.yaml"));
  const RobotParams p = loadParams(sc.params_path);
  const SimulationResult plain = simulate(sc, p);
  ASSERT_GT(plain.summary.peakWheelTorque(), 5.0);  // [N m] the paper's 5.22
  DynamicBounds b;
  b.torque_fraction = 0.1;  // 4 N m of otbot1's 40
  const SimulationResult r = simulate(sc, p, {}, runnerFilter(p, b, Vector3(20.0, 20.0, 10.0)));
  EXPECT_GT(r.summary.rate_limited_steps, 1000);
  // The step's torque as the limiter predicts it is the inverse model's of the same step, a
  // period apart in configuration.
  EXPECT_LE(r.summary.peakWheelTorque(), 4.0 * (1.0 + 1e-3));
  EXPECT_GT(r.summary.peakWheelTorque(), 4.0 * 0.99);  // it does use what it may
  // Slower to speed up and to stop: longer, and still at rest and in pull at the end.
  EXPECT_GT(r.summary.duration, plain.summary.duration + 0.2);
  EXPECT_TRUE(r.summary.pull_throughout);
  EXPECT_EQ(r.samples.back().qd.head<3>().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT(r.samples[r.samples.size() - 2].qd.head<3>().cwiseAbs().maxCoeff(), 0.05);
}

TEST(DynamicLimiter, RefusesBadBoundsAndInput) {
  EXPECT_THROW(runnerFilter(test::otbot1(), DynamicBounds{0, 0.0}, kAccel), config::Error);
  const RobotParams p = test::otbot1();
  const Configuration c;
  const Vector3 z = Vector3::Zero();
  EXPECT_THROW(limitDynamics(p, c, z, Vector3(std::nan(""), 0, 0), Vector3(20, 20, 10), kDt, on()),
               std::invalid_argument);
  EXPECT_THROW(limitDynamics(p, c, z, z, Vector3(20, 20, 10), 0.0, on()), std::invalid_argument);
  EXPECT_THROW(limitDynamics(p, c, z, z, z, kDt, on()), std::invalid_argument);  // accel_max 0
}

}  // namespace
}  // namespace odd::drive
