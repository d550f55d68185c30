// The scene file (YAML): body, garments, materials, pinned sets, time step, solver. Read once
// into plain structs that validate themselves.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/material.h"
#include "hood_cloth/physics/newton.h"

namespace hood_cloth {

/// Thrown for an unusable scene file; what() names the file, the key and the reason.
class SceneError : public Error {
 public:
  using Error::Error;
};

/// A set of garment vertices that follows a frame rigidly (a waistband on the pelvis, a towel
/// corner in a gripper). The offsets are taken in the scene's rest configuration.
struct PinSetConfig {
  std::string name;
  std::string frame;  ///< a body link name or one of SceneConfig::frames
  std::vector<int> vertices;
  /// A target the rigid offset carries inside the body (a waistband on the pelvis as the
  /// abdomen flexes into it) is lifted out along the nearest body face's normal to
  /// physics.collision_eps outside it, where the free cloth rests against the body: cloth held
  /// against skin rides on it. false keeps the rigid offset. Scene key `outside_body`.
  bool outside_body = true;
};

struct GarmentConfig {
  std::string name;
  std::string mesh;         ///< absolute path of the rest mesh (world frame, body at rest)
  double mesh_scale = 1.0;  ///< file units -> metres
  Material material;
  std::vector<PinSetConfig> pins;
};

struct BodyConfig {
  /// "urdf" (URDF + joint motion), "mesh_sequence" (posed meshes), or "none".
  std::string type = "urdf";
  std::string urdf;  ///< absolute path
  bool prefer_collision = true;
  std::string motion;  ///< absolute path of the body-motion bag
  std::string joint_states_topic = "/joint_states";
  std::string world_frame = "world";
  std::string root_frame;  ///< URDF root link; its pose is world -> root_frame on /tf
  Isometry rest_root = Isometry::Identity();  ///< root pose of the rest configuration
  std::string mesh_pattern;                   ///< mesh_sequence: printf pattern of files
  double mesh_fps = 30.0;
};

/// A frame that is not a body link (a gripper), posed from /tf in a motion bag.
struct ExternalFrameConfig {
  std::string name;
  Isometry rest_pose = Isometry::Identity();  ///< world -> frame in the rest configuration
};

/// The `network` solver: a trained HOOD network (model_file.h) in place of the Newton solve.
struct NetworkSolverConfig {
  std::string weights;  ///< absolute path of the .safetensors model ("" none)
  int threads = 1;      ///< engine threads, the caller's included (0: one per hardware thread)
  /// Evaluate the incremental potential at each prediction for the step's report (its energy
  /// terms and the gradient norm over the free DOFs, GarmentStepReport::newton). false skips
  /// that and the potential's per-step preparation (contact queries), which then runs only when
  /// the fallback guard needs Newton's step: a live node's saving. Scene key
  /// `solver: {report_energy: ...}`.
  bool report_energy = true;
  /// The engine's matrix precision: "float32" (the default; parity with libtorch) or "bfloat16"
  /// (EngineOptions::bf16: about twice the matrix throughput where the CPU has AVX512_BF16,
  /// accelerations within ~1.5e-2 of float32's largest; float32 elsewhere). Scene key
  /// `solver: {precision: ...}`.
  std::string precision = "float32";
  /// Newton iterations run from the network's step on the same incremental potential (the
  /// network as the reference solver's initial guess; solver.max_line_search and the tolerances
  /// apply; contacts refreshed only with refine_contact_rounds): 0, the default, publishes the
  /// network's step itself.
  /// Each iteration costs an assembly and one or two sparse Cholesky factorizations (the exact
  /// Hessian first, the projected one where it is not positive definite): measured, about twice
  /// a reference iteration from coasting. Scene key `solver: {refine_iterations: ...}`, 0 - 100.
  int refine_iterations = 0;
  /// Contact refresh rounds after the refinement (NewtonOptions::contact_rounds,
  /// solve_with_contact_refresh): each gives the free vertices the refined step left inside the
  /// body a contact with the face nearest them at t+1 and runs refine_iterations more from it; a
  /// round that adds none ends them, so steps with nothing inside cost nothing more. 0, the
  /// default, keeps the method's contacts (the nearest face at t). Scene key
  /// `solver: {refine_contact_rounds: ...}`, 0 - 100; used only with refine_iterations > 0.
  int refine_contact_rounds = 0;
  /// Move the network's step along the segment from coasting (x_t + (x_t - x_{t-1}), pins at
  /// their targets) to the lowest incremental potential of a few trials (SegmentSearch,
  /// physics/segment_search.h: one gradient and 2 - 5 energy values), before any refinement, so
  /// the published step is never above both coasting and the network's step in energy. Off by
  /// default (HOOD publishes the network's step). Scene key `solver: {line_search: ...}`.
  bool line_search = false;
  /// Iterations of Jacobi-preconditioned nonlinear conjugate gradients on the incremental
  /// potential (JacobiPcg, physics/jacobi_pcg.h: a rigid translation step and a preconditioned
  /// step each, a few gradients and energy values, no factorization) run from the network's
  /// step, after the line search and before the strain limit and the lift: they remove the
  /// stiff, high-frequency part of its error and its drift. 0, the default, is off (HOOD
  /// publishes the network's step). Scene key `solver: {smoothing_iterations: ...}`, 0 - 100.
  int smoothing_iterations = 0;
  /// Move each free vertex that the network's step (after the line search and the strain limit,
  /// before any refinement) leaves inside the body at t+1 out along its nearest body face's normal
  /// to physics.collision_eps outside it (lift_out_of_body(), as pin targets are lifted): an
  /// inelastic contact response after the prediction, since the next step's velocity is taken
  /// from the lifted positions. HOOD has none; the network alone lets a fast body part through
  /// the cloth (the thigh through the skirt). One nearest-face query per free vertex. Off by
  /// default. Scene key `solver: {lift_out_of_body: ...}`.
  bool lift_out_of_body = false;
  /// When > 0, the largest edge stretch (l / l_rest - 1, dimensionless) the network's step may
  /// leave: after the line search and before the lift (and, while the lift moves vertices, again
  /// after it, four rounds of both at most: correct_network_step()), limit_edge_stretch()
  /// (physics/strain_limit.h: Provot's deformation constraints, Gauss-Seidel over the mesh edges,
  /// up to strain_limit_iterations sweeps) shortens every longer edge to it. A correction to keep a
  /// step from tearing the cloth, not physics: it moves vertices off the potential's minimum. 0,
  /// the default, is off. Scene keys `solver: {strain_limit: ..., strain_limit_iterations: ...}`
  /// (>= 0; 1 - 1000, default 50).
  double strain_limit = 0.0;
  int strain_limit_iterations = 50;

  /// What is done to the network's step before it is published, in that order, as a phrase
  /// list for logs and diagnostics, e.g. "line search from coasting, 3 Jacobi-PCG smoothing
  /// iteration(s), edges stretched past 20%
  /// shortened to it, free vertices inside the body lifted out, 1 Newton iteration(s) from its
  /// step"; "" when the network's step is published as predicted.
  std::string describe_step_corrections() const;
};

/// Adaptive substeps of the Newton reference (scene keys `solver: {max_substeps, substep_strain}`).
/// A body part that sweeps through the cloth within one step (a hand flinging it at 3 m/s, a
/// leg whipping up into a hem) stretches it in that one implicit step far more than the same
/// motion resolved finely does: the tube top on the CMU walk 131_01, 35% at dt 1/30, 21% at
/// 1/60, 8% at 1/120. A step in which some mesh edge's stretch (l / l_rest - 1, counted from 0
/// for a compressed edge) grows by more than `strain` is solved again from the same state as n
/// equal substeps, n = 2 and doubled until no substep's growth exceeds `strain` or n reaches
/// `max`; the body and the pin frames are interpolated between t and t+1 (link poses slerped,
/// body vertices carried rigidly by their link; a body given as meshes linearly per vertex).
/// Steps below the bound are unchanged.
struct SubstepConfig {
  int max = 8;          ///< most substeps per step; 1 turns substepping off (1 - 64)
  double strain = 0.1;  ///< largest growth of an edge's stretch in one solve (> 0)
};

/// The rest switch (scene key `rest`): a garment whose inputs have been still for a while and
/// that barely moves is held where it is, skipping its solver (network or Newton) and contact
/// queries, until its body neighbourhood or a pin frame moves again.
struct RestConfig {
  bool enabled = true;
  /// Consecutive steps with the inputs and the garment still before the garment sleeps.
  int still_steps = 15;
  /// m per step: body vertices near the garment and pin targets moving less than this are still.
  double body_speed = 1e-4;
  /// m per step: a garment whose fastest free vertex moves less than this is still.
  double garment_speed = 5e-4;
  /// m: body vertices within this distance of the garment's bounding box count as near.
  double wake_distance = 0.05;
};

/// The network guard (scene key `fallback`): a network step whose garment is not finite,
/// stretches an edge or sinks a vertex into the body beyond these bounds is not published;
/// Newton's implicit step of the same state replaces it for that garment (and when that fails
/// too, the garment holds its state).
struct FallbackConfig {
  bool enabled = true;
  double max_edge_strain = 1.0;   ///< max |l / l_rest - 1| over mesh edges (1: twice the length)
  double max_penetration = 0.02;  ///< m, deepest free garment vertex inside the body
};

struct SceneConfig {
  std::string name;
  std::string path;          ///< the YAML file this was read from
  std::string package_root;  ///< folder of the hood_cloth package.xml, for package://
  double dt = 1.0 / 30.0;    ///< s, one simulation step per body frame
  BodyConfig body;
  std::vector<GarmentConfig> garments;
  std::vector<ExternalFrameConfig> frames;
  std::string frames_motion;  ///< absolute path of a bag with /tf for `frames` ("" none)
  PhysicsParams physics;
  std::string solver = "newton";  ///< "newton" (the reference) or "network"
  /// solver.* of the Newton solver. Scenes refresh contacts (solver.contact_rounds, default 6:
  /// a step whose solution is inside a body face it was not held against is solved again with
  /// that face, up to 6 times; a round that adds no contact ends it), which the method's energy
  /// (nearest face at t) leaves out; 0 turns it off.
  NewtonOptions newton = [] {
    NewtonOptions o;
    o.contact_rounds = 6;
    return o;
  }();
  SubstepConfig substeps;       ///< solver.max_substeps, solver.substep_strain (Newton solver)
  NetworkSolverConfig network;  ///< solver.weights, solver.threads of the network solver
  RestConfig rest;              ///< rest.* (both solvers)
  FallbackConfig fallback;      ///< fallback.* (network solver)

  /// Reads and validates a scene file. Relative paths resolve against the file's folder,
  /// package://hood_cloth/... against the package root. Garments may be given inline or as
  /// `file: other.yaml` holding the same keys. Throws SceneError naming the file and key.
  static SceneConfig load(const std::string& path);
  /// As load(), from the YAML `text` of a scene file at `path` (relative paths resolve against
  /// its folder, the package root is found from it; the file itself need not exist).
  static SceneConfig parse(const std::string& text, const std::string& path);
  /// Throws SceneError naming the file and the bad value; for the network solver also when
  /// solver.weights is not given or names no existing file (the model itself is read and
  /// checked by SceneModel::build).
  void validate() const;
};

/// Overrides the scene's solver from outside the scene file (a command-line option, a node
/// parameter): `solver` ("newton" or "network"; "" keeps config.solver) and the network's
/// `weights` (path relative to `base_dir`, absolute, or package://hood_cloth/...; "" keeps
/// config.network.weights), then validates the result. `where` names the source of the
/// override in errors (e.g. "hood_sim --weights"). Throws SceneError naming `where` for an
/// unknown solver, weights that do not resolve to a file, or the network solver without
/// weights; and as validate() does.
void override_solver(SceneConfig& config, const std::string& solver, const std::string& weights,
                     const std::string& base_dir, const std::string& where);

/// Walks up from `path` to the first folder holding a package.xml; "" when none.
std::string find_package_root(const std::string& path);

}  // namespace hood_cloth
