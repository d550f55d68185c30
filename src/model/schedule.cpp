#include "hood_cloth/model/schedule.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

namespace hood_cloth {
namespace {

std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

std::string level_token(int level) {
  return level == 0 ? std::string("f") : fmt::format("c{}", level - 1);
}

}  // namespace

std::vector<ScheduleStep> parse_schedule(const std::string& text, int num_levels) {
  const auto fail = [&](size_t step, const std::string& why) {
    return ModelError(fmt::format("schedule '{}': step {}: {}", text, step + 1, why));
  };
  if (trim(text).empty()) throw ModelError("schedule '': the schedule is empty");
  std::vector<ScheduleStep> steps;
  std::vector<std::vector<int>> stack;  // body-level restrictions opened by d:
  std::vector<int> current;             // in force now (empty: none)
  const std::vector<std::string> parts = split(text, '|');
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string part = trim(parts[i]);
    ScheduleStep step;
    const size_t colon = part.find(':');
    if (colon != std::string::npos) {
      const std::string prefix = trim(part.substr(0, colon));
      if (prefix == "d") {
        step.change = ScheduleStep::Change::kDown;
      } else if (prefix == "u") {
        step.change = ScheduleStep::Change::kUp;
      } else {
        throw fail(i, fmt::format("unknown prefix '{}:' (use d: or u:)", prefix));
      }
      part = trim(part.substr(colon + 1));
    }
    if (part.empty()) throw fail(i, "no edge levels");
    for (const std::string& raw : split(part, ',')) {
      const std::string token = trim(raw);
      int level = -1;
      if (token == "f") {
        level = 0;
      } else if (token.size() >= 2 && token[0] == 'c' &&
                 std::all_of(token.begin() + 1, token.end(),
                             [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
        if (token.size() > 4) throw fail(i, fmt::format("coarse level '{}' is too large", token));
        level = std::stoi(token.substr(1)) + 1;
      } else {
        throw fail(i, fmt::format("unknown edge level '{}' (use f or c0, c1, ...)", token));
      }
      if (level >= num_levels) {
        throw fail(i, fmt::format("level '{}' needs {} hierarchy levels, the network has {}", token,
                                  level + 1, num_levels));
      }
      if (std::find(step.levels.begin(), step.levels.end(), level) != step.levels.end()) {
        throw fail(i, fmt::format("level '{}' is listed twice", token));
      }
      step.levels.push_back(level);
    }
    if (step.change == ScheduleStep::Change::kDown) {
      stack.push_back(current);
      current = step.levels;
      std::sort(current.begin(), current.end());
    } else if (step.change == ScheduleStep::Change::kUp) {
      if (stack.empty()) throw fail(i, "'u:' without an open 'd:'");
      current = stack.back();
      stack.pop_back();
    }
    step.body_levels = current;
    steps.push_back(std::move(step));
  }
  return steps;
}

std::string format_schedule(const std::vector<ScheduleStep>& steps) {
  std::string out;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (i > 0) out += '|';
    if (steps[i].change == ScheduleStep::Change::kDown) out += "d:";
    if (steps[i].change == ScheduleStep::Change::kUp) out += "u:";
    for (size_t k = 0; k < steps[i].levels.size(); ++k) {
      if (k > 0) out += ',';
      out += level_token(steps[i].levels[k]);
    }
  }
  return out;
}

std::vector<int> schedule_levels(const std::vector<ScheduleStep>& steps) {
  std::vector<int> levels;
  for (const ScheduleStep& s : steps) levels.insert(levels.end(), s.levels.begin(), s.levels.end());
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  return levels;
}

}  // namespace hood_cloth
