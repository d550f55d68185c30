// The message-passing schedule of the HOOD network, written in the reference implementation's
// syntax (models/postcvpr.py, "architecture"): steps separated by '|', each a comma-separated
// list of edge levels, "f" the fine mesh edges and "cN" the coarse level N (our hierarchy level
// N + 1). A step prefixed "d:" goes down: from it on, body edges connect only garment nodes that
// lie on an edge of the step's levels; a step prefixed "u:" goes up: it restores the body-edge
// restriction in force before the matching "d:" (a stack). Whitespace around tokens is ignored.
//
// HOOD's default, 15 steps in a U shape:
//   f,c0|f,c0|f,c0|d:c0,c1|c0,c1|c0,c1|d:c1|c1|c1|u:c0,c1|c0,c1|c0,c1|u:f,c0|f,c0|f,c0
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a network configuration that cannot be used (schedule syntax, sizes, a model file
/// that does not match); what() names the input and the reason.
class ModelError : public Error {
 public:
  using Error::Error;
};

/// HOOD's 15-step U-shaped schedule.
inline constexpr const char* kHoodSchedule =
    "f,c0|f,c0|f,c0|d:c0,c1|c0,c1|c0,c1|d:c1|c1|c1|u:c0,c1|c0,c1|c0,c1|u:f,c0|f,c0|f,c0";

/// One message-passing step.
struct ScheduleStep {
  enum class Change { kNone, kDown, kUp };
  /// Hierarchy levels whose edges pass messages, in the order written (0 = "f", l = "c{l-1}").
  std::vector<int> levels;
  Change change = Change::kNone;
  /// Levels whose nodes the body edges are restricted to during this step (empty: no
  /// restriction, every body edge takes part). Follows the d:/u: stack.
  std::vector<int> body_levels;
};

/// Parses `text`. `num_levels` is the number of hierarchy levels available (fine included), so
/// "cN" needs N + 1 < num_levels. Throws ModelError naming the schedule, the step and the reason
/// on: an empty schedule or step, an unknown level token, a level beyond the hierarchy, a level
/// repeated in a step, an unknown prefix, or a "u:" with no open "d:".
std::vector<ScheduleStep> parse_schedule(const std::string& text, int num_levels);

/// The schedule in canonical text form (no whitespace); parse_schedule(format_schedule(s), n)
/// gives s back.
std::string format_schedule(const std::vector<ScheduleStep>& steps);

/// Sorted, unique levels used by any step of `steps` (the levels that need encoders).
std::vector<int> schedule_levels(const std::vector<ScheduleStep>& steps);

}  // namespace hood_cloth
