// The per-step CSV of hood_sim and hood_stress (--steps-csv): one row per garment per step with
// the solver's work (Newton iterations, residual, contacts the refresh added), the most
// stretched and the most compressed edge with the body link nearest each, the deepest vertex
// inside the body and how many vertices are inside it (count_inside: hood_eval's measure). What a
// run's summary gives as maxima, this says when and where.
#pragma once

#include <fstream>
#include <string>

#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {

/// Written beside its name (`path` + ".partial") and renamed into place by finish(), so that a
/// run that stops early leaves no half-written file under the name (the destructor removes the
/// partial one).
class StepsCsv {
 public:
  /// Opens the partial file (creating `path`'s folder) and writes the header. `model` must
  /// outlive the object. Throws Error naming the file when it cannot be written.
  StepsCsv(const SceneModel& model, std::string path);
  ~StepsCsv();
  StepsCsv(const StepsCsv&) = delete;
  StepsCsv& operator=(const StepsCsv&) = delete;

  /// One row per garment of `state`'s last step (state.last_reports, state.x_curr: world, m),
  /// numbered state.frame at state.time (s). Links are named within 5 cm of `sim`'s body.
  void write(const Simulator& sim, const SceneState& state);
  /// Closes the file and renames it to its name. Throws Error when writing it failed.
  void finish();
  /// Closes and removes the partial file.
  void discard();

  const std::string& path() const { return path_; }

 private:
  const SceneModel& model_;
  std::string path_, partial_;
  std::ofstream out_;
};

}  // namespace hood_cloth
