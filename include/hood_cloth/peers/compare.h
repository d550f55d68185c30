// hood_peers: the peers (Bullet, MuJoCo) against the project's converged Newton rollout from the
// same start on the same scene and body motion: run time per frame, distance to Newton, edge
// strain, penetration of the body, non-finite frames.
#pragma once

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "hood_cloth/peers/peer.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/viz/plot.h"

namespace hood_cloth::peers {

/// One network model for the method "network" of compare_case().
struct NetworkRun {
  /// The method is "network:LABEL" ("network" when empty, "networkLABEL" when LABEL starts with
  /// '+', as the refined runs of run_peers_command are named: "network+newton1").
  std::string label;
  const SceneModel* model = nullptr;  ///< the scene with the network solver; not owned
};

struct CompareOptions {
  int frames = 90;                             ///< steps (body frames) per method
  std::vector<int> compare_frames{1, 10, 30};  ///< RMS to Newton after these frames (and the end)
  std::vector<std::string> methods{"newton", "network", "bullet", "mujoco"};
  /// The same scene with the network solver, one per model, for the method "network": each runs
  /// as method "network:LABEL" (or "network" where the label is empty). None: not applicable.
  std::vector<NetworkRun> networks;
  BulletOptions bullet;
  MujocoOptions mujoco;
  std::ostream* log = nullptr;  ///< progress, when given
  /// When not empty: writes each method's last frame there as GARMENT_METHOD.obj.
  std::string dump_dir;
};

/// One method on one case.
struct MethodResult {
  std::string method;
  bool applicable = true;
  std::string note;      ///< the peer's setup(), or why it does not apply
  int frames = 0;        ///< frames stepped
  double median_ms = 0;  ///< median wall time of one frame (all its substeps), ms
  /// RMS over the free (unpinned) vertices of the distance to the Newton rollout, mm, after each
  /// compare frame and at the end (the last entry); NaN where not finite.
  std::vector<double> rms_mm;
  double max_edge_strain = 0;  ///< max over frames and mesh edges of |l / l_rest - 1|
  double max_penetration = 0;  ///< m, deepest vertex inside the body over the frames
  double inside_share = 0;     ///< vertex-frames inside the body / vertex-frames
  int nan_frames = 0;          ///< frames with a non-finite vertex
};

/// One garment on one motion.
struct CaseResult {
  std::string name, scene, garment, motion;
  int vertices = 0;
  bool has_body = false;
  double dt = 0;
  int frames = 0;
  std::vector<int> compare_frames;  ///< the frames of MethodResult::rms_mm but its last (the end)
  std::vector<MethodResult> methods;
};

/// The scene of method "newtonK": `model` with Newton stopped after `iterations` per step, one
/// solve per step. The contact refresh and the adaptive substeps are off, since each would add
/// solves, so that K is the whole budget of a step. Throws Error when iterations < 1.
SceneModel truncated_newton_model(const SceneModel& model, int iterations);

/// Runs every method of options.methods on garment `garment` of `model` (built with the Newton
/// solver; "newtonK" is the same Newton stopped after K iterations per step; "network" runs
/// each of options.networks, the same scene with the network solver, as its own method) over
/// `frames` (frames[0] the start: the rest frame; frames[k] the body at step k; options.frames
/// steps, or fewer when fewer frames are given). Newton is the Simulator's step (the model's own
/// solver settings); the peers are built with peer_scene(). A peer that cannot take the garment
/// (PeerError) is reported as not applicable with the reason. Throws Error on a bad garment index,
/// fewer than 2 frames, a model whose solver is not Newton, an unknown method, or a network entry
/// with no scene.
CaseResult compare_case(const SceneModel& model, int garment, const std::vector<BodyFrame>& frames,
                        const CompareOptions& options);

/// Results as JSON (NaN as null), with the command, the machine and `blas` (the BLAS that ran:
/// to_json(BlasRuntime); omitted when null) under "run".
std::string compare_json(const std::vector<CaseResult>& cases, const std::string& command,
                         const std::string& machine, const nlohmann::json& blas = nullptr);
/// One row per case and method.
std::string compare_csv(const std::vector<CaseResult>& cases);
/// A plain-text table.
std::string compare_table(const std::vector<CaseResult>& cases);
/// One panel per case: each method's RMS distance to Newton (mm, after 30 frames, or at the end of
/// shorter runs) against its median ms per frame, log axes; converged Newton as a vertical line at
/// its time. For write_plot_png().
std::vector<PlotPanel> compare_plot(const std::vector<CaseResult>& cases);

/// The hood_peers command.
struct PeersCommandOptions {
  /// Cases: "SCENE.yaml" (its own motion) or "SCENE.yaml:MOTION.bag".
  std::vector<std::string> cases;
  int frames = 90;
  std::vector<std::string> methods{"newton",  "newton1", "newton2", "newton3",
                                   "newton5", "network", "bullet",  "mujoco"};
  /// The network's models for "network", each "PATH" or "LABEL=PATH" (path or package://; the
  /// scene's solver keys otherwise). See network_weights().
  std::vector<std::string> weights{"package://hood_cloth/models/default/model.safetensors"};
  /// For each model and each K here, one more run of it with the scene key
  /// solver.refine_iterations = K (K Newton iterations from the network's step), labelled
  /// "LABEL+newtonK". Each in [1, 100].
  std::vector<int> refine_iterations;
  /// Also run each model with the scene key solver.line_search (its step line-searched on the
  /// potential from coasting), labelled "LABEL+ls".
  bool line_search = false;
  std::string output;   ///< prefix: writes OUTPUT.json, .csv, .txt and .png (the plot) ("" = none)
  std::string command;  ///< recorded in the JSON
  std::string machine;  ///< recorded in the JSON
  int bullet_substeps = 8;
  int mujoco_substeps = 17;
  std::string mujoco_solver = "CG";
  std::string dump_dir;  ///< each case's and method's last frame as OBJ ("" = none)
  /// OpenBLAS's thread pool for the run (CHOLMOD's kernels in every Newton step), set here rather
  /// than inherited from OPENBLAS_NUM_THREADS: the rollouts depend on it (see blas_runtime.h).
  /// >= 1; recorded in the outputs with the kernels that ran.
  int blas_threads = 1;
};
/// A --weights entry: "LABEL=PATH", or "PATH", whose label is then the model file's folder name
/// (models/small/model.safetensors: "small").
struct NetworkWeights {
  std::string label, path;
};
/// Parses the --weights entries. One entry keeps the label empty (the method stays "network", as
/// in results written before several models could be given). Throws Error on an empty path or
/// label, or two entries with the same label.
std::vector<NetworkWeights> network_weights(const std::vector<std::string>& entries);

/// The scene of each network run of a comparison: `config` with the network solver on each
/// model, then on each model with each K of `refine_iterations` (solver.refine_iterations = K),
/// as (label for NetworkRun, scene), then, when `line_search`, on each model with
/// solver.line_search. Labels: the model's, "LABEL+newtonK" and "LABEL+ls". Relative model
/// paths resolve against `base_dir`. Throws Error on a K outside [1, 100], and what
/// override_solver throws on a bad model path.
std::vector<std::pair<std::string, SceneConfig>> network_run_scenes(
    const SceneConfig& config, const std::vector<NetworkWeights>& weights,
    const std::vector<int>& refine_iterations, const std::string& base_dir,
    bool line_search = false);

/// Runs the cases, prints the table, writes the files. Returns 0. Throws Error on bad input.
int run_peers_command(const PeersCommandOptions& options);

}  // namespace hood_cloth::peers
