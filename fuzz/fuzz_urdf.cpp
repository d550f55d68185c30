// libFuzzer harness: BodyModel::from_urdf_string() (tinyxml, urdfdom, link meshes, primitives)
// and forward kinematics (link_poses, pose) of what it accepts. Relative mesh paths resolve to
// the mesh seeds (fuzz/corpus/mesh_files). Any exception other than hood_cloth::Error is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_common.h"
#include "hood_cloth/body/body_model.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("ROS_PACKAGE_PATH", "", 1);  // package:// names resolve nowhere: no file system crawl
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    hood_cloth::BodyLoadOptions options;
    options.package_paths["hood_cloth"] = HOOD_SOURCE_DIR;
    const hood_cloth::BodyModel body = hood_cloth::BodyModel::from_urdf_string(
        xml, HOOD_SOURCE_DIR "/fuzz/corpus/mesh_files", "fuzz.urdf", options);
    if (body.link_names().empty()) return 0;
    if (body.link_index(body.root_link()) != 0) std::abort();
    for (const hood_cloth::BodyJoint& j : body.joints()) {
      if (body.joint_index(j.name) < 0) std::abort();
    }
    const int n = static_cast<int>(body.joints().size());
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = std::sin(1.7 * i + static_cast<double>(size));
    hood_cloth::Isometry root = hood_cloth::Isometry::Identity();
    root.translation() << 0.1, -0.2, 0.3;
    const std::vector<hood_cloth::Isometry> frames = body.link_poses(q, root);
    if (frames.size() != body.link_names().size()) std::abort();
    hood_cloth::Points x;
    body.pose(q, root, x);
    if (x.rows() != body.num_vertices()) std::abort();
    for (int f = 0; f < body.faces().rows(); ++f) {
      for (int k = 0; k < 3; ++k) {
        if (body.faces()(f, k) < 0 || body.faces()(f, k) >= body.num_vertices()) std::abort();
      }
    }
    hood_cloth::fuzz::accepted("urdf");
  } catch (const hood_cloth::Error& e) {
    hood_cloth::fuzz::rejected(e);
  }
  return 0;
}
