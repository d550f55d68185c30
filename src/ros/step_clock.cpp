#include "hood_cloth/ros/step_clock.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace {

// Stamps this close are the same instant (ROS stamps are integer nanoseconds).
constexpr double kSameStamp = 1e-9;
// Rounding margin in grid units: wall-clock stamps (~1e9 s) carry ~1e-7 s of double error.
constexpr double kGridEps = 1e-4;

}  // namespace

StepClock::StepClock(const Options& options) : options_(options) {
  if (!std::isfinite(options.dt) || options.dt <= 0) {
    throw Error(fmt::format("StepClock: dt {} s is not > 0", options.dt));
  }
  if (!(options.tolerance >= 0 && options.tolerance <= 0.5)) {
    throw Error(fmt::format("StepClock: tolerance {} is not in [0, 0.5] (fraction of dt)",
                            options.tolerance));
  }
  if (!std::isfinite(options.max_gap) || options.max_gap <= 0) {
    throw Error(fmt::format("StepClock: max_gap {} s is not > 0", options.max_gap));
  }
  if (options.lead_in_steps < 0) {
    throw Error(fmt::format("StepClock: lead_in_steps {} is negative", options.lead_in_steps));
  }
  if (options.max_steps < 0) {
    throw Error(fmt::format("StepClock: max_steps {} is negative", options.max_steps));
  }
}

StepClock::Plan StepClock::plan(double stamp, double busy) const {
  Plan p;
  const double dt = options_.dt;
  if (!started_) {
    p.verdict = Verdict::kStart;
  } else if (stamp < last_stamp_ - kSameStamp) {
    p.verdict = Verdict::kBackwards;
  } else if (stamp <= last_stamp_ + kSameStamp) {
    p.verdict = Verdict::kRepeat;
  } else if (stamp - last_stamp_ > options_.max_gap && busy < 0.5 * (stamp - last_stamp_)) {
    p.verdict = Verdict::kGap;
  } else {
    p.verdict = Verdict::kStep;
  }
  if (p.restart()) {
    // The rest configuration sits lead_in_steps grid steps before the first input.
    p.anchor = stamp - options_.lead_in_steps * dt;
    p.first_index = 0;
    p.steps = options_.lead_in_steps;
    p.output_offset = 0;
    return p;
  }
  p.anchor = anchor_;
  p.first_index = index_;
  // The last grid index at or before stamp + tolerance.
  const auto target =
      static_cast<long>(std::floor((stamp - anchor_) / dt + options_.tolerance + kGridEps));
  p.steps = static_cast<int>(std::max(0L, target - index_));
  if (options_.max_steps > 0 && p.steps > options_.max_steps) {
    // Move the grid so that max_steps steps end exactly at the stamp.
    p.retimed = true;
    p.steps = options_.max_steps;
    p.anchor = stamp - static_cast<double>(index_ + p.steps) * dt;
  }
  p.output_offset = stamp - (p.anchor + static_cast<double>(index_ + p.steps) * dt);
  return p;
}

void StepClock::commit(double stamp, const Plan& plan) {
  started_ = true;
  anchor_ = plan.anchor;
  index_ = plan.first_index + plan.steps;
  last_stamp_ = stamp;
}

}  // namespace hood_cloth
