#include "hood_cloth/ros/render_scene.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/viz/render.h"

namespace hood_cloth {
namespace {

const Eigen::Vector3f kBodyColor(0.78f, 0.74f, 0.70f);
const Eigen::Vector3f kGarmentColors[] = {
    {0.20f, 0.42f, 0.75f}, {0.75f, 0.30f, 0.25f}, {0.25f, 0.60f, 0.35f}, {0.80f, 0.60f, 0.15f}};

// A camera in front of the scene (x forward, from the front-right), framing every point.
Camera frame_camera(const std::vector<const Points*>& clouds, int width, int height) {
  Eigen::AlignedBox3d box;
  for (const auto* p : clouds) {
    for (Eigen::Index i = 0; i < p->rows(); ++i) box.extend(Vec3(p->row(i).transpose()));
  }
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.target = box.center();
  const double radius = 0.5 * box.diagonal().norm();
  const double distance = 1.15 * radius / std::sin(0.5 * cam.vertical_fov_deg * M_PI / 180.0);
  cam.eye = cam.target + distance * Vec3(0.85, -0.45, 0.25).normalized();
  return cam;
}

}  // namespace

void render_scenes(const RenderSceneOptions& options) {
  if (options.scenes.empty()) throw Error("render: no scene given");
  if (!options.garment_bag.empty() && options.scenes.size() != 1) {
    throw Error("render: a garment bag goes with exactly one scene");
  }
  std::vector<Image> panels;
  for (const auto& scene_path : options.scenes) {
    const SceneConfig config = SceneConfig::load(scene_path);
    const SceneModel model = SceneModel::build(config);
    BodyFrame body = rest_frame(model);
    std::vector<Points> garments;
    for (const auto& g : model.garments) garments.push_back(g.cloth.rest);

    if (!options.garment_bag.empty()) {
      const auto frames = read_garment_bag(options.garment_bag);
      if (frames.empty()) throw Error(fmt::format("{}: no garment messages", options.garment_bag));
      const double t0 = frames.front().stamp, t1 = frames.back().stamp;
      const double want = options.time < 0 ? 0.5 * (t0 + t1) : t0 + options.time;
      // The garment states nearest in time to `want`, and the body posed at that stamp.
      double stamp = t0;
      for (const auto& f : frames) {
        if (std::abs(f.stamp - want) < std::abs(stamp - want)) stamp = f.stamp;
      }
      for (const auto& f : frames) {
        if (f.stamp != stamp) continue;
        for (size_t g = 0; g < model.garments.size(); ++g) {
          if (model.garments[g].name == f.garment) garments[g] = f.vertices;
        }
      }
      if (model.body && !config.body.motion.empty()) {
        std::vector<std::string> joints;
        for (const auto& j : model.body->joints()) joints.push_back(j.name);
        const auto motion = read_joint_motion_bag(
            config.body.motion, config.body.joint_states_topic, joints, config.body.world_frame,
            config.body.root_frame.empty() ? model.body->root_link() : config.body.root_frame,
            config.body.rest_root);
        Eigen::VectorXd q;
        Isometry root;
        sample_motion(motion, stamp - motion.start_stamp, q, root);
        pose_body_frame(model, q, root, {}, stamp, body);
      }
    }
    std::vector<RenderMesh> meshes;
    std::vector<const Points*> clouds;
    if (body.body.rows() > 0) {
      meshes.push_back({&body.body, &model.body_faces, kBodyColor});
      clouds.push_back(&body.body);
    }
    for (size_t g = 0; g < garments.size(); ++g) {
      meshes.push_back({&garments[g], &model.garments[g].cloth.faces, kGarmentColors[g % 4]});
      clouds.push_back(&garments[g]);
    }
    panels.push_back(render(meshes, frame_camera(clouds, options.width, options.height)));
  }
  const auto parent = std::filesystem::path(options.output).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  write_png(concat_horizontal(panels), options.output);
}

}  // namespace hood_cloth
