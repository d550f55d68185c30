#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hood_cloth/ros/step_clock.h"

namespace hood_cloth {
namespace {

using Verdict = StepClock::Verdict;
constexpr double kDt = 1.0 / 30.0;

StepClock::Options options(int lead_in = 0) {
  StepClock::Options o;
  o.dt = kDt;
  o.tolerance = 0.25;
  o.max_gap = 0.5;
  o.lead_in_steps = lead_in;
  return o;
}

// Feeds `stamps` and returns the steps planned for each.
std::vector<int> steps_for(StepClock& clock, const std::vector<double>& stamps) {
  std::vector<int> steps;
  for (double s : stamps) {
    const auto plan = clock.plan(s);
    clock.commit(s, plan);
    steps.push_back(plan.steps);
  }
  return steps;
}

TEST(StepClock, OneStepPerFrameAtTheScenesRate) {
  StepClock clock(options());
  const double t0 = 1.7e9;  // wall-clock stamps: double rounding must not skip or double steps
  const auto first = clock.plan(t0);
  EXPECT_EQ(first.verdict, Verdict::kStart);
  EXPECT_EQ(first.steps, 0);
  clock.commit(t0, first);
  for (int k = 1; k < 300; ++k) {
    const double t = t0 + k * kDt;
    const auto plan = clock.plan(t);
    ASSERT_EQ(plan.verdict, Verdict::kStep);
    ASSERT_EQ(plan.steps, 1) << "frame " << k;
    EXPECT_NEAR(plan.output_offset, 0.0, 1e-6);
    EXPECT_NEAR(plan.relative_time(1, kDt), k * kDt, 1e-9);
    clock.commit(t, plan);
  }
  EXPECT_EQ(clock.index(), 299);
}

TEST(StepClock, JitterWithinTheToleranceKeepsOneStepPerFrame) {
  StepClock clock(options());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.2 * kDt, 0.2 * kDt);
  std::vector<double> stamps{10.0};
  for (int k = 1; k < 200; ++k) stamps.push_back(10.0 + k * kDt + jitter(rng));
  const auto steps = steps_for(clock, stamps);
  for (size_t k = 1; k < steps.size(); ++k) EXPECT_EQ(steps[k], 1) << "frame " << k;
}

TEST(StepClock, SlowInputIsSubStepped) {
  StepClock clock(options());
  std::vector<double> stamps;
  for (int k = 0; k < 10; ++k) stamps.push_back(5.0 + k * 0.1);  // 10 Hz
  const auto steps = steps_for(clock, stamps);
  for (size_t k = 1; k < steps.size(); ++k) EXPECT_EQ(steps[k], 3) << "frame " << k;
}

TEST(StepClock, FastInputStepsOnlyOnTheGrid) {
  StepClock clock(options());
  const double period = 0.01;  // 100 Hz
  int total = 0;
  clock.commit(0.0, clock.plan(0.0));
  for (int k = 1; k <= 300; ++k) {
    const double t = k * period;
    const auto plan = clock.plan(t);
    EXPECT_LE(plan.steps, 1);
    // The answer is the last step, moved on by at most one dt (and back by the tolerance).
    EXPECT_GE(plan.output_offset, -0.25 * kDt - 1e-9);
    EXPECT_LT(plan.output_offset, kDt);
    total += plan.steps;
    clock.commit(t, plan);
  }
  EXPECT_NEAR(total, 3.0 / kDt, 1.0);  // 3 s simulated at 30 steps per second
}

TEST(StepClock, BackwardsGapsAndRepeatsAreRecognised) {
  StepClock clock(options());
  steps_for(clock, {1.0, 1.0 + kDt, 1.0 + 2 * kDt});
  EXPECT_EQ(clock.plan(1.0 + 2 * kDt).verdict, Verdict::kRepeat);
  EXPECT_EQ(clock.plan(1.0 + 2 * kDt).steps, 0);
  const auto back = clock.plan(0.5);
  EXPECT_EQ(back.verdict, Verdict::kBackwards);
  EXPECT_TRUE(back.restart());
  EXPECT_EQ(back.steps, 0);
  EXPECT_DOUBLE_EQ(back.anchor, 0.5);
  const auto gap = clock.plan(1.0 + 2 * kDt + 0.6);
  EXPECT_EQ(gap.verdict, Verdict::kGap);
  EXPECT_TRUE(gap.restart());
  // Plans change nothing until committed.
  EXPECT_EQ(clock.index(), 2);
  EXPECT_DOUBLE_EQ(clock.last_stamp(), 1.0 + 2 * kDt);
  clock.commit(0.5, back);
  EXPECT_EQ(clock.index(), 0);
  EXPECT_EQ(clock.plan(0.5 + kDt).steps, 1);
  clock.restart();
  EXPECT_EQ(clock.plan(7.0).verdict, Verdict::kStart);
}

TEST(StepClock, AGapOfTheCallersOwnIsBoundedNotAReset) {
  auto o = options();
  o.max_steps = 4;
  StepClock clock(o);
  steps_for(clock, {1.0, 1.0 + kDt});
  // 3 s later, but the caller was busy all along (a solver slower than real time).
  const double t = 1.0 + kDt + 3.0;
  const auto busy = clock.plan(t, 2.9);
  EXPECT_EQ(busy.verdict, Verdict::kStep);
  EXPECT_TRUE(busy.retimed);
  EXPECT_EQ(busy.steps, 4);
  EXPECT_EQ(busy.first_index, 1);
  EXPECT_NEAR(busy.anchor + busy.relative_time(4, kDt), t, 1e-9);
  EXPECT_NEAR(busy.output_offset, 0.0, 1e-9);
  clock.commit(t, busy);
  EXPECT_EQ(clock.plan(t + kDt).steps, 1);  // on the moved grid from then on
  // The same gap with the caller idle: the input paused (or jumped), so start over.
  EXPECT_EQ(clock.plan(t + 3.0, 0.1).verdict, Verdict::kGap);
  EXPECT_EQ(clock.plan(t + 3.0).verdict, Verdict::kGap);
  // Within the limit nothing is moved.
  const auto two = clock.plan(t + 2 * kDt, 0.0);
  EXPECT_FALSE(two.retimed);
  EXPECT_EQ(two.steps, 2);
}

TEST(StepClock, LeadInStepsFromRestBeforeTheFirstFrame) {
  StepClock clock(options(15));
  const auto plan = clock.plan(2.0);
  EXPECT_EQ(plan.verdict, Verdict::kStart);
  EXPECT_EQ(plan.steps, 15);
  EXPECT_NEAR(plan.anchor, 2.0 - 15 * kDt, 1e-12);
  EXPECT_NEAR(plan.anchor + plan.relative_time(15, kDt), 2.0, 1e-12);
  EXPECT_NEAR(plan.output_offset, 0.0, 1e-12);
  clock.commit(2.0, plan);
  EXPECT_EQ(clock.plan(2.0 + kDt).steps, 1);
}

TEST(StepClock, RejectsBadOptions) {
  auto o = options();
  o.dt = 0;
  EXPECT_THROW(StepClock{o}, Error);
  o = options();
  o.tolerance = 0.7;
  EXPECT_THROW(StepClock{o}, Error);
  o = options();
  o.max_gap = std::nan("");
  EXPECT_THROW(StepClock{o}, Error);
  o = options(-1);
  EXPECT_THROW(StepClock{o}, Error);
  o = options();
  o.max_steps = -2;
  EXPECT_THROW(StepClock{o}, Error);
}

}  // namespace
}  // namespace hood_cloth
