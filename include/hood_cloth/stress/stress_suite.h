// The numerical-stability stress suite (issue 7): long rollouts of a scene's garments under abuse
// (faster motion, materials at and beyond the training ranges, other time steps, a teleported
// body, jerked grippers), with the network and the Newton reference, each measured by NaN count,
// edge strain, penetration depth, energy drift and the frames it takes to recover from each
// abrupt event. The same code runs the short suite of the tests and the full benchmark command
// (hood_stress).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "hood_cloth/physics/material.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
class SceneMotion;
}

namespace hood_cloth::stress {

/// Which material a condition gives every garment: the scene's own, every parameter (area
/// density, mu, lambda, bending) at the training range's lower or upper bound, or at half the
/// lower / twice the upper bound (beyond anything the network saw).
enum class MaterialBound { kScene, kMin, kMax, kHalfMin, kDoubleMax };

/// One way of abusing a scene. Abrupt events (teleport, jerk) happen every
/// StressOptions::event_every motion frames.
struct StressCondition {
  std::string name;
  double speed = 1.0;  ///< the motion is played at this rate (1: as recorded)
  double dt = 0.0;     ///< s, the step (and the motion's sampling); 0: the scene's dt
  MaterialBound material = MaterialBound::kScene;
  /// m: at each event the body (every vertex, every frame pins may follow) jumps by this along
  /// world +x, and back at the next event; 0: none.
  double teleport = 0.0;
  /// m: at each event the scene's external frames (grippers) jump by this along world +x, stay
  /// there for StressOptions::jerk_hold frames and jump back; 0: none.
  double jerk = 0.0;
};

/// The suite's conditions: speed_1x (the reference case), speed_2x, speed_4x, dt_1/60,
/// dt_1/15, material_min, material_max, material_min/2, material_max*2, teleport_0.5m (scenes
/// with a body) and jerk_0.25m (scenes with external frames).
std::vector<StressCondition> standard_conditions();

/// `material` with bound `bound` of `range` applied to every parameter (kScene: unchanged).
Material bounded_material(const Material& material, const MaterialRange& range,
                          MaterialBound bound);

struct StressOptions {
  /// Motion frames at least; the motion is looped and the phase runs on to the end of the loop it
  /// is in, so that the body is back at the motion's end (rest) when the final settle starts.
  int frames = 10000;
  int settle_frames = 60;  ///< steps at rest before and after the motion (energy reference)
  int event_every = 150;   ///< motion frames between abrupt events (teleport, jerk)
  int jerk_hold = 5;       ///< frames a jerked gripper stays displaced
  /// Recovery after an event: the first frame from the event on with no vertex deeper than this
  /// (m) in the body and no edge strain above max(recover_strain, the largest strain of the
  /// recover_window frames before the event).
  double recover_penetration = 2e-3;
  double recover_strain = 0.2;
  int recover_window = 30;
  MaterialRange range;          ///< the training ranges, for the material conditions
  std::ostream* log = nullptr;  ///< progress lines, when given
  /// When not empty, the run's steps CSV (StepsCsv: one row per garment per step, settles
  /// included: steps 1 to settle_frames are the first settle), renamed into place at the end.
  std::string steps_csv;
  /// When not empty, the run's garment bag (hood_cloth/GarmentMesh, one message per garment per
  /// step, stamped from the motion's start; as hood_sim writes), renamed into place at the end:
  /// to look at a failure in rviz. A long network run's bag is large (about 60 MB per 1000 steps
  /// of the skirt).
  std::string bag;
};

/// One garment of one scene under one condition with one solver.
struct StressResult {
  std::string scene, motion, garment, condition, solver;
  /// The network's weights file, relative to the package's root when under it (as
  /// run_stress_command records it; a resumed run refuses lines of another model). Empty for
  /// Newton and in a results line written before it was recorded.
  std::string model;
  int vertices = 0;
  int requested_frames = 0;  ///< the motion frames asked for (the run's key with the names)
  double dt = 0;             ///< s
  double speed = 1;          ///< motion rate
  int motion_frames = 0;     ///< motion-phase steps taken (whole loops, >= StressOptions::frames)
  int steps = 0;             ///< all steps: settle, motion, settle
  int nan_frames = 0;        ///< steps with a non-finite vertex (the rollout stops at the first)
  int first_nan_frame = -1;  ///< step of the first, -1 none
  /// Steps the node's network guard (scene key `fallback`) would have replaced: not finite, or
  /// beyond its strain or penetration bound. The suite runs the network without the guard.
  int guard_frames = 0;
  double max_edge_strain = 0;  ///< max |l/l_rest - 1| over edges and steps
  double max_edge_stretch = 0;
  /// The step (1-based over settle, motion, settle) of max_edge_strain's first occurrence: steps
  /// 1 to settle_frames are the first settle. -1 when unknown (a results line written before it
  /// was recorded).
  int max_strain_step = -1;
  double max_penetration = 0;  ///< m, deepest vertex inside the body over the steps (NaN: none)
  /// Mechanical energy (kinetic + stretching + bending + gravity, J) after the first settle and
  /// after the last one, both with the body at rest; drift = end - start (J) and as the rise of
  /// the garment's centre of mass that much energy would give (mm). NaN when not finite.
  double energy_start = 0, energy_end = 0, energy_drift = 0, drift_mm = 0;
  /// The garment's weight (N: its mass times gravity), which turns those energies into mm of
  /// rise. NaN when unknown (a results line written before it was recorded, with no drift).
  double weight = 0;
  /// Fastest garment vertex in the last step (m/s): whether the last settle came to rest, so
  /// that a drift is a rest state's energy, not a swing's. NaN when not finite (or read from a
  /// results file written before it was recorded).
  double end_speed = 0;
  int events = 0;  ///< abrupt events in the motion phase
  /// Largest number of frames from an event to recovery (see StressOptions) over the events that
  /// recovered before the next event; -1 when there were none.
  int max_recover_frames = -1;
  int unrecovered_events = 0;  ///< events with no recovery before the next event or the end
  double median_ms = 0;        ///< median wall time of one step, ms
  double seconds = 0;          ///< wall time of the whole run, s
  /// OpenBLAS's thread pool during the run (CHOLMOD's kernels in the Newton steps; the rollouts
  /// depend on it, see blas_runtime.h); -1 when unknown (not OpenBLAS, or read from a results
  /// line written before it was recorded).
  int blas_threads = -1;
  /// Newton: steps solved in substeps (SubstepConfig) and steps with a pin target lifted out of
  /// the body (PinSetConfig::outside_body); -1 when unknown (a results line written before they
  /// were recorded).
  int substep_steps = -1, pin_lift_steps = -1;
  /// Network with solver.lift_out_of_body: steps in which it lifted free vertices out of the
  /// body; 0 for the other solvers, -1 when unknown (a results line written before it was
  /// recorded).
  int free_lift_steps = -1;
};

/// Runs every garment of `base` (the scene with its solver: "newton" or "network", results name
/// the network with its corrections as StressCommandOptions::solvers names them, e.g.
/// "network+ls" with solver.line_search; the rest switch and the network guard are
/// turned off here) under `condition` for
/// `motion_frames_min` motion frames or more (whole loops of `motion`, which must be built on a
/// model with the same body and frames), between two settles. Returns one result per garment.
/// Throws Error on a condition that does not apply to the scene (teleport without a body, jerk
/// without external frames) or bad options, PhysicsError on an invalid material.
std::vector<StressResult> run_stress(const SceneModel& base, SceneMotion& motion,
                                     const StressCondition& condition, int motion_frames_min,
                                     const StressOptions& options);

/// Whether `condition` applies to the scene: teleports need a body, jerks external frames.
bool applies(const StressCondition& condition, const SceneModel& model);

/// Results as JSON (NaN as null) with the command and the machine under "run"; one result as a
/// JSON object (a line of the resumable results file) and back.
std::string stress_json(const std::vector<StressResult>& results, const std::string& command,
                        const std::string& machine);
std::string result_line(const StressResult& result);
StressResult parse_result_line(const std::string& line);
/// One row per result.
std::string stress_csv(const std::vector<StressResult>& results);
/// A plain-text table, the network and Newton side by side per garment and condition.
std::string stress_table(const std::vector<StressResult>& results);
/// The README's Markdown tables: every network run longer than one loop, then each Newton run
/// beside the network's run of the same frames ("-" where that one has not run), then (when there
/// are any) each run of the network with corrections ("network+ls", "network+limit+lift"...; a
/// table per variant) beside the plain network's of the same frames.
/// "over rest mm": the energy after the first settle and after the last one (the first table: the
/// last one only) above Newton's after its first settle under the same condition (the garment's
/// rest state), as mm of the garment's rise; "-" without a Newton run of that condition.
std::string stress_markdown(const std::vector<StressResult>& results);

/// The hood_stress command.
struct StressCommandOptions {
  /// Cases: "SCENE.yaml" (its own motion) or "SCENE.yaml:MOTION.bag".
  std::vector<std::string> cases;
  std::vector<std::string> conditions;  ///< names of standard_conditions() ("" / empty: all)
  /// "network", the network with corrections appended in this order: "+ls" (its step
  /// line-searched from coasting, scene key solver.line_search), "+limit" (its edges' stretch
  /// limited to strain_limit, solver.strain_limit), "+lift" (the free vertices it leaves inside
  /// the body lifted out, solver.lift_out_of_body), e.g. "network+limit+lift"; and "newton".
  std::vector<std::string> solvers{"network", "newton"};
  int frames = 10000;  ///< motion frames of the network runs (line-searched too)
  /// The "+limit" runs' solver.strain_limit: the physics acceptance's bound on edge stretch.
  double strain_limit = 0.2;
  int newton_frames = 1;  ///< motion frames of the Newton runs (1: one loop of the motion)
  int threads = 1;        ///< the network engine's threads
  std::string weights = "package://hood_cloth/models/default/model.safetensors";
  /// Prefix: OUTPUT.jsonl holds one line per finished run and is read back on a restart (runs
  /// already there are skipped); OUTPUT.json, .csv and .txt are rewritten from it at the end.
  std::string output;
  std::string command, machine;  ///< recorded in the JSON
  /// OpenBLAS's thread pool for the runs, set here rather than inherited from
  /// OPENBLAS_NUM_THREADS; >= 1, recorded in each result line.
  int blas_threads = 1;
  /// Runs nothing: rewrites OUTPUT.json, .csv and .txt from OUTPUT.jsonl (e.g. after
  /// concatenating the lines of runs made in parallel).
  bool report_only = false;
  /// When not empty, a folder that gets each run's steps CSV, named
  /// SCENE_MOTION_CONDITION_SOLVER.steps.csv ('/' in a condition's name as '-', '*' as 'x').
  std::string steps_csv_dir;
  /// When not empty, a folder that gets each run's garment bag, SCENE_MOTION_CONDITION_SOLVER.bag.
  std::string bag_dir;
  StressOptions suite;
};
/// Runs the cases (skipping runs already in OUTPUT.jsonl), prints the table, writes the files.
/// Returns 0. Throws Error on bad input (an unknown condition or solver, a scene or bag that
/// cannot be read, an unreadable results file).
int run_stress_command(const StressCommandOptions& options);

}  // namespace hood_cloth::stress
