// Building a SceneModel around a body given at run time (a URDF from robot_description, a body
// mesh from a topic) and editing a model while the node runs (pin sets, materials, frames).
// Plain core types, no ROS. After any edit, Simulators built on the model must be rebuilt:
// they hold references into it.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {

/// SceneModel::build(config) with `body` in place of the scene's URDF file: the same model
/// (links first in frame_names, pins on links resolved at the rest pose q = 0, root at
/// config.body.rest_root) for a body parsed elsewhere. config.body.type must be "urdf". Throws
/// SceneError as SceneModel::build does, and when a link name is also a scene frame name.
SceneModel build_scene_model(const SceneConfig& config, BodyModel body);

/// Gives a model without a body (scene body type "none") the body mesh `faces` (F x 3) at rest
/// `rest` (N x 3, world, m), e.g. from the first message of a body-mesh topic. Throws Error on
/// a model that has a URDF body, empty or out-of-range faces, or non-finite rest positions.
void set_body_mesh(SceneModel& model, const Triangles& faces, const Points& rest);

/// Index of garment `name` in model.garments, or -1.
int garment_index(const SceneModel& model, const std::string& name);

/// Appends an external frame (one not among the body links) called `name` whose rest pose is
/// `rest_pose` (world); returns its index in frame_names. Returns the existing index when the
/// name is already a frame. Throws Error on an empty name.
int add_external_frame(SceneModel& model, const std::string& name, const Isometry& rest_pose);

/// Adds pin set `pin` (frame index, vertices, offsets `local` in that frame) to garment
/// `garment` and rebuilds its cloth model with the union of the pinned vertices (and its network
/// graph, with the network solver). Throws Error
/// naming the garment and set on a bad garment or frame index, an empty or duplicate set name,
/// no vertices, out-of-range vertices, or offsets of the wrong size; the model is unchanged then.
void attach_pin_set(SceneModel& model, int garment, PinSet pin);

/// Removes pin set `name` from garment `garment` and rebuilds its cloth model (and network
/// graph); those vertices move freely from the next step on (unless another set pins them).
/// Throws Error naming the garment when there is no such set; the model is unchanged then.
void detach_pin_set(SceneModel& model, int garment, const std::string& name);

/// Sets the material of garment `garment` (cloth model rebuilt: masses and bending weights
/// follow). Throws PhysicsError naming the garment on an invalid material; the model is
/// unchanged then.
void set_garment_material(SceneModel& model, int garment, const Material& material);

}  // namespace hood_cloth
