// The shape of a HOOD network: sizes, hierarchy depth, message-passing schedule, and the
// constants its input features depend on. Stored in every model file (model_file.h), shared by
// the libtorch trainer and the inference engine. Method doc (docs/hood-method.md) sections 1-3.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "hood_cloth/model/schedule.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

/// Continuous node features, in order: velocity x_t - x_{t-1} (3, m per frame), unit vertex
/// normal (3), time step (1, s), log(mass) (1, log kg), with NetworkConfig::jacobi_step_feature
/// the Jacobi step (3, m; physics/jacobi_step.h), then bending, mu, lambda mapped to [0, 1] (3).
/// The first NetworkConfig::node_normalized_features() are standardised; the material values are
/// not. These constants are the widths without the Jacobi step.
constexpr int kNodeContinuousFeatures = 11;
constexpr int kNodeNormalizedFeatures = 8;
/// Width of the optional Jacobi-step node feature.
constexpr int kJacobiStepFeatures = 3;
/// Garment edge features (mesh edges and coarse edges): x_src - x_dst at t (3), its norm, the
/// same at rest (3), its norm, dt, then the 3 material values (not standardised).
constexpr int kEdgeFeatures = 12;
constexpr int kEdgeNormalizedFeatures = 9;
/// Body edge features: x_cloth,t - x_body,t (3), norm, x_cloth,t - x_body,t+1 (3), norm, dt; the
/// body -> cloth direction has the vectors negated. All standardised.
constexpr int kBodyEdgeFeatures = 9;

/// Node types (HOOD's NodeType values 0-3). Body nodes that no body edge touches are not part of
/// our graphs, so kBodyOmitted never occurs in them; it keeps the embedding HOOD-shaped.
enum NodeType : int { kNodeNormal = 0, kNodeBody = 1, kNodeBodyOmitted = 2, kNodePinned = 3 };
constexpr int kNumNodeTypes = 4;

/// Largest latent_size and embedding sizes a configuration may have (validate()).
constexpr int kMaxNetworkWidth = 1 << 16;
/// Largest mlp_hidden_layers a configuration may have (validate()).
constexpr int kMaxHiddenLayers = 64;

/// Network hyper-parameters and feature constants.
struct NetworkConfig {
  /// Width of every latent vector and hidden layer (HOOD: 128).
  int latent_size = 128;
  /// Hidden layers per MLP (HOOD: 2): Linear(in, latent) -> ReLU -> [Linear(latent, latent) ->
  /// ReLU] x (hidden - 1) -> Linear(latent, out) -> LayerNorm (no LayerNorm in the decoder).
  int mlp_hidden_layers = 2;
  /// Coarse levels of the garment hierarchy (HOOD's schedule uses 2: c0, c1).
  int num_coarse_levels = 2;
  /// Message-passing schedule (schedule.h syntax).
  std::string schedule = kHoodSchedule;
  /// Width of the learned node-type embedding (HOOD: 9, from nn.Embedding(9, 9)), so that the
  /// node encoder sees HOOD's 24 features: 3 + 9 + 4 + 3 + 1 + 1 + 3.
  int node_type_embedding_size = 9;
  /// Width of the learned hierarchy-level embedding (HOOD: 4).
  int level_embedding_size = 4;
  /// Body edges join a garment vertex to its nearest body vertex within this radius (m).
  double body_edge_radius = 0.03;
  /// The material ranges the material features are mapped to [0, 1] over (log scale for mu and
  /// bending, linear for lambda).
  MaterialRange material_range;
  /// Whether the nodes see one Jacobi step of the stretch, bending and gravity terms from the
  /// inertial guess 2 x_t - x_{t-1} (physics/jacobi_step.h): the local force residual, in metres,
  /// which the edge features only hold as small differences of large numbers. Not in HOOD.
  bool jacobi_step_feature = false;
  /// The physics constants that step uses (the training's PhysicsParams): m and m/s^2.
  double feature_thickness = 4.7e-4;
  double feature_gravity = 9.81;

  /// Number of hierarchy levels, fine included.
  int num_levels() const { return num_coarse_levels + 1; }
  /// Width of the node encoder's input: continuous features plus both embeddings.
  int node_input_size() const {
    return node_continuous_features() + node_type_embedding_size + level_embedding_size;
  }
  /// Continuous node features per node (11, or 14 with the Jacobi step).
  int node_continuous_features() const {
    return kNodeContinuousFeatures + (jacobi_step_feature ? kJacobiStepFeatures : 0);
  }
  /// The standardised ones among them (8, or 11 with the Jacobi step).
  int node_normalized_features() const {
    return kNodeNormalizedFeatures + (jacobi_step_feature ? kJacobiStepFeatures : 0);
  }
  /// The parsed schedule. Throws ModelError when it does not parse.
  std::vector<ScheduleStep> steps() const;
  /// Throws ModelError naming `where` and the field when a value is out of range (sizes < 1 or
  /// above kMaxNetworkWidth / kMaxHiddenLayers,
  /// coarse levels outside [0, 8], radius not finite and > 0, material ranges not ordered and
  /// positive, schedule invalid, feature thickness or gravity not finite, thickness not > 0).
  void validate(const std::string& where) const;
  /// JSON text of every field.
  std::string to_json() const;
  /// Parses to_json() output and validates it (the Jacobi-step fields are optional: files written
  /// before them have none). Throws ModelError naming `where` on malformed JSON, a missing or
  /// mistyped field, or an invalid value.
  static NetworkConfig from_json(const std::string& text, const std::string& where);
};

/// The three material features (bending, mu, lambda) of `material`, mapped to [0, 1] over
/// `range` (bending and mu log-scale, lambda linear). Values outside the range map outside
/// [0, 1]; they are not clamped.
std::array<float, 3> material_features(const Material& material, const MaterialRange& range);

}  // namespace hood_cloth
