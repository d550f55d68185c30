// libFuzzer harness: the checks that turn incoming body messages into a body (body_input.h): a
// stream of sensor_msgs/JointState (merged into a URDF body's joints, then posed) and
// hood_cloth/BodyMesh messages, filled from the input by FuzzedDataProvider. (The messages are
// not deserialized with ros::serialization: its vector lengths are trusted, so a lying length
// makes it allocate gigabytes before anything of ours runs; roscpp bounds a message by the bytes
// it received.) A bug is: an exception, non-finite joint positions from the merger, or a body
// mesh accepted with indices outside its vertices, or a rejected one that changed the state.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/ros/body_input.h"

namespace {

const char* const kUrdf = R"(<robot name="fuzz">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm"><collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="wheel"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="slider"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="arm"/><child link="wheel"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/></joint>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
</robot>)";

const hood_cloth::BodyModel& body() {
  static const hood_cloth::BodyModel model =
      hood_cloth::BodyModel::from_urdf_string(kUrdf, "", "fuzz_body_input.urdf");
  return model;
}

double value(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3:
      return in.ConsumeBool() ? std::numeric_limits<double>::max()
                              : std::numeric_limits<double>::lowest();
    case 4:
      return in.ConsumeFloatingPoint<double>();
    default:
      return in.ConsumeFloatingPointInRange(-10.0, 10.0);
  }
}

void joint_state(FuzzedDataProvider& in, hood_cloth::JointStateMerger& merger) {
  static const char* const kNames[] = {"shoulder", "spin", "slide", "base", ""};
  sensor_msgs::JointState msg;
  const int names = in.ConsumeIntegralInRange(0, 6);
  for (int i = 0; i < names; ++i) {
    msg.name.push_back(in.ConsumeBool() ? std::string(kNames[in.ConsumeIntegralInRange(0, 4)])
                                        : in.ConsumeRandomLengthString(12));
  }
  const int positions =
      in.ConsumeIntegralInRange(0, 3) == 0 ? in.ConsumeIntegralInRange(0, 6) : names;
  for (int i = 0; i < positions; ++i) msg.position.push_back(value(in));
  const Eigen::VectorXd before = merger.positions();
  const hood_cloth::InputCheck check = merger.merge(msg);
  if (!check.usable && merger.positions() != before) std::abort();
  if (!merger.positions().allFinite()) std::abort();  // the body must stay posable
  hood_cloth::Points x;
  body().pose(merger.positions(), hood_cloth::Isometry::Identity(), x);
}

void body_mesh(FuzzedDataProvider& in, hood_cloth::Points& x, hood_cloth::Triangles& faces) {
  hood_cloth::BodyMesh msg;
  const int vertices = in.ConsumeIntegralInRange(0, 24);
  for (int i = 0; i < vertices; ++i) {
    geometry_msgs::Point p;
    p.x = in.ConsumeIntegralInRange(0, 15) == 0 ? value(in) : in.ConsumeFloatingPoint<float>();
    p.y = in.ConsumeFloatingPointInRange(-1.0, 1.0);
    p.z = in.ConsumeFloatingPointInRange(-1.0, 1.0);
    msg.vertices.push_back(p);
  }
  const int indices = in.ConsumeIntegralInRange(0, 40);
  for (int k = 0; k < indices; ++k) {
    msg.triangles.push_back(in.ConsumeIntegralInRange(0, 15) == 0
                                ? in.ConsumeIntegral<std::uint32_t>()
                                : in.ConsumeIntegralInRange<std::uint32_t>(0, vertices));
  }
  const int expected = in.ConsumeBool() ? 0 : in.ConsumeIntegralInRange(0, 24);
  const hood_cloth::Points x0 = x;
  const hood_cloth::Triangles faces0 = faces;
  const hood_cloth::InputCheck check = hood_cloth::read_body_mesh(msg, expected, x, faces);
  if (!check.usable) {
    if (x != x0 || faces != faces0 || check.problem.empty()) std::abort();
    return;
  }
  if (x.rows() != vertices || !x.allFinite() || faces.rows() == 0) std::abort();
  if (expected > 0 && x.rows() != expected) std::abort();
  for (int f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces(f, k) < 0 || faces(f, k) >= x.rows()) std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  hood_cloth::JointStateMerger merger(body());
  hood_cloth::Points x;
  hood_cloth::Triangles faces;
  try {
    while (in.remaining_bytes() > 0) {
      switch (in.ConsumeIntegralInRange(0, 4)) {
        case 0:
          merger.clear();
          break;
        case 1:
        case 2:
          joint_state(in, merger);
          break;
        default:
          body_mesh(in, x, faces);
          break;
      }
    }
  } catch (const hood_cloth::Error&) {
    std::abort();  // nothing here may throw: a live node reports and keeps serving
  }
  return 0;
}
