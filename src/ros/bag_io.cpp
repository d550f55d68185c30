#include "hood_cloth/ros/bag_io.h"

#include <fmt/format.h>
#include <hood_cloth/GarmentMesh.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/ros/msg_conversions.h"

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {

void open_for_read(rosbag::Bag& bag, const std::string& path) {
  if (!fs::exists(path)) throw BagError(fmt::format("{}: bag not found", path));
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw BagError(fmt::format("{}: not a readable bag: {}", path, e.what()));
  }
}

// All /tf and /tf_static transforms of a bag in a tf2 buffer that keeps the whole bag.
void load_tf(rosbag::Bag& bag, const std::string& path, tf2::BufferCore& buffer,
             std::vector<geometry_msgs::TransformStamped>* all) {
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}));
  for (const auto& m : view) {
    auto tf = m.instantiate<tf2_msgs::TFMessage>();
    if (!tf)
      throw BagError(fmt::format("{}: {} does not hold tf2_msgs/TFMessage", path, m.getTopic()));
    const bool is_static = m.getTopic() == "/tf_static";
    for (const auto& t : tf->transforms) {
      const auto& r = t.transform.rotation;
      const auto& p = t.transform.translation;
      if (!std::isfinite(r.x + r.y + r.z + r.w + p.x + p.y + p.z)) {
        throw BagError(fmt::format("{}: non-finite transform {} -> {} at {:.6f} s", path,
                                   t.header.frame_id, t.child_frame_id, t.header.stamp.toSec()));
      }
      buffer.setTransform(t, "bag", is_static);
      if (all) all->push_back(t);
    }
  }
}

Isometry lookup(const tf2::BufferCore& buffer, const std::string& path, const std::string& world,
                const std::string& frame, double stamp) {
  try {
    return tf2::transformToEigen(buffer.lookupTransform(world, frame, ros::Time(stamp)));
  } catch (const tf2::TransformException& e) {
    throw BagError(fmt::format("{}: no transform {} -> {} at {:.6f} s: {}", path, world, frame,
                               stamp, e.what()));
  }
}

void open_for_write(rosbag::Bag& bag, const std::string& path) {
  try {
    if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
    bag.open(path, rosbag::bagmode::Write);
    bag.setCompression(rosbag::compression::LZ4);
  } catch (const std::exception& e) {
    throw BagError(fmt::format("{}: cannot write bag: {}", path, e.what()));
  }
}

geometry_msgs::TransformStamped to_msg(const Isometry& pose, const std::string& parent,
                                       const std::string& child, double stamp) {
  geometry_msgs::TransformStamped t = tf2::eigenToTransform(pose);
  t.header.frame_id = parent;
  t.header.stamp = ros::Time(stamp);
  t.child_frame_id = child;
  return t;
}

}  // namespace

JointMotion read_joint_motion_bag(const std::string& path, const std::string& joint_topic,
                                  const std::vector<std::string>& joint_order,
                                  const std::string& world_frame, const std::string& root_frame,
                                  const Isometry& rest_root) {
  rosbag::Bag bag;
  open_for_read(bag, path);
  JointMotion motion;
  motion.name = fs::path(path).stem().string();
  motion.joint_names = joint_order;
  std::vector<double> stamps;
  {
    rosbag::View view(bag, rosbag::TopicQuery(joint_topic));
    if (view.size() == 0) throw BagError(fmt::format("{}: no messages on {}", path, joint_topic));
    for (const auto& m : view) {
      auto js = m.instantiate<sensor_msgs::JointState>();
      if (!js) {
        throw BagError(
            fmt::format("{}: {} does not hold sensor_msgs/JointState", path, joint_topic));
      }
      const double stamp =
          js->header.stamp.isZero() ? m.getTime().toSec() : js->header.stamp.toSec();
      if (js->position.size() != js->name.size()) {
        throw BagError(fmt::format("{}: JointState at {:.6f} s has {} names but {} positions", path,
                                   stamp, js->name.size(), js->position.size()));
      }
      Eigen::VectorXd q(static_cast<Eigen::Index>(joint_order.size()));
      for (size_t j = 0; j < joint_order.size(); ++j) {
        const auto it = std::find(js->name.begin(), js->name.end(), joint_order[j]);
        if (it == js->name.end()) {
          throw BagError(fmt::format("{}: JointState at {:.6f} s lacks joint '{}'", path, stamp,
                                     joint_order[j]));
        }
        const double v = js->position[static_cast<size_t>(it - js->name.begin())];
        if (!std::isfinite(v)) {
          throw BagError(fmt::format("{}: JointState at {:.6f} s: joint '{}' is not finite", path,
                                     stamp, joint_order[j]));
        }
        q[static_cast<Eigen::Index>(j)] = v;
      }
      if (!stamps.empty() && !(stamp > stamps.back())) {
        throw BagError(
            fmt::format("{}: JointState stamps do not increase ({:.6f} s after {:.6f} s)", path,
                        stamp, stamps.back()));
      }
      stamps.push_back(stamp);
      motion.positions.push_back(q);
    }
  }
  tf2::BufferCore buffer(ros::Duration(1e6));
  load_tf(bag, path, buffer, nullptr);
  const bool has_root =
      !root_frame.empty() && buffer._frameExists(root_frame) && buffer._frameExists(world_frame);
  motion.start_stamp = stamps.front();
  for (double s : stamps) {
    motion.times.push_back(s - stamps.front());
    motion.root_poses.push_back(has_root ? lookup(buffer, path, world_frame, root_frame, s)
                                         : rest_root);
  }
  if (stamps.size() > 1) motion.rate_hz = (stamps.size() - 1) / (stamps.back() - stamps.front());
  motion.validate();
  return motion;
}

FrameMotion read_frame_motion_bag(const std::string& path, const std::string& world_frame,
                                  const std::vector<std::string>& frames) {
  rosbag::Bag bag;
  open_for_read(bag, path);
  tf2::BufferCore buffer(ros::Duration(1e6));
  std::vector<geometry_msgs::TransformStamped> all;
  load_tf(bag, path, buffer, &all);
  FrameMotion motion;
  motion.name = fs::path(path).stem().string();
  motion.frame_names = frames;
  if (frames.empty()) throw BagError(fmt::format("{}: no frames asked for", path));
  std::set<double> stamp_set;
  for (const auto& t : all) {
    if (t.child_frame_id == frames.front()) stamp_set.insert(t.header.stamp.toSec());
  }
  for (const auto& f : frames) {
    if (!buffer._frameExists(f))
      throw BagError(fmt::format("{}: frame '{}' is not on /tf", path, f));
  }
  if (stamp_set.empty())
    throw BagError(fmt::format("{}: frame '{}' has no transforms", path, frames.front()));
  const std::vector<double> stamps(stamp_set.begin(), stamp_set.end());
  motion.start_stamp = stamps.front();
  for (double s : stamps) motion.times.push_back(s - stamps.front());
  motion.poses.resize(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    for (double s : stamps)
      motion.poses[f].push_back(lookup(buffer, path, world_frame, frames[f], s));
  }
  if (stamps.size() > 1) motion.rate_hz = (stamps.size() - 1) / (stamps.back() - stamps.front());
  motion.validate();
  return motion;
}

void write_joint_motion_bag(const std::string& path, const JointMotion& motion,
                            const std::string& joint_topic, const std::string& world_frame,
                            const std::string& root_frame) {
  motion.validate();
  rosbag::Bag bag;
  open_for_write(bag, path);
  for (int i = 0; i < motion.num_frames(); ++i) {
    const double stamp = motion.start_stamp + motion.times[static_cast<size_t>(i)];
    sensor_msgs::JointState js;
    js.header.stamp = ros::Time(stamp);
    js.name = motion.joint_names;
    const auto& q = motion.positions[static_cast<size_t>(i)];
    js.position.assign(q.data(), q.data() + q.size());
    bag.write(joint_topic, js.header.stamp, js);
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(
        to_msg(motion.root_poses[static_cast<size_t>(i)], world_frame, root_frame, stamp));
    bag.write("/tf", js.header.stamp, tf);
  }
  bag.close();
}

void write_frame_motion_bag(const std::string& path, const FrameMotion& motion,
                            const std::string& world_frame) {
  motion.validate();
  rosbag::Bag bag;
  open_for_write(bag, path);
  for (int i = 0; i < motion.num_frames(); ++i) {
    const double stamp = motion.start_stamp + motion.times[static_cast<size_t>(i)];
    tf2_msgs::TFMessage tf;
    for (size_t f = 0; f < motion.frame_names.size(); ++f) {
      tf.transforms.push_back(to_msg(motion.poses[f][static_cast<size_t>(i)], world_frame,
                                     motion.frame_names[f], stamp));
    }
    bag.write("/tf", ros::Time(stamp), tf);
  }
  bag.close();
}

struct GarmentBagWriter::Impl {
  rosbag::Bag bag;
  hood_cloth::GarmentMesh msg;  // reused between writes
};

GarmentBagWriter::GarmentBagWriter(const std::string& path, const std::string& frame_id)
    : impl_(std::make_unique<Impl>()), path_(path), frame_id_(frame_id) {
  tmp_path_ = path + ".partial";
  open_for_write(impl_->bag, tmp_path_);
}

GarmentBagWriter::~GarmentBagWriter() {
  if (impl_) {
    try {
      impl_->bag.close();
    } catch (...) {
    }
    std::error_code ec;
    fs::remove(tmp_path_, ec);
  }
}

void GarmentBagWriter::write(double stamp, const std::string& garment, const Points& x,
                             const Points& velocity, const Triangles& faces) {
  auto& msg = impl_->msg;
  fill_garment_mesh(ros::Time(stamp), frame_id_, garment, x, vertex_normals(x, faces), velocity,
                    faces, msg);
  try {
    impl_->bag.write("/hood_cloth/" + garment + "/mesh", msg.header.stamp, msg);
  } catch (const rosbag::BagException& e) {
    throw BagError(fmt::format("{}: write failed: {}", tmp_path_, e.what()));
  }
  ++messages_;
}

void GarmentBagWriter::close() {
  try {
    impl_->bag.close();
    fs::rename(tmp_path_, path_);
  } catch (const std::exception& e) {
    throw BagError(fmt::format("{}: cannot finish bag: {}", path_, e.what()));
  }
  impl_.reset();
}

std::vector<GarmentBagFrame> read_garment_bag(const std::string& path) {
  rosbag::Bag bag;
  open_for_read(bag, path);
  std::vector<GarmentBagFrame> frames;
  rosbag::View view(bag);
  for (const auto& m : view) {
    auto g = m.instantiate<hood_cloth::GarmentMesh>();
    if (!g) continue;
    GarmentBagFrame f;
    f.stamp = g->header.stamp.toSec();
    f.garment = g->garment_name;
    f.vertices.resize(static_cast<Eigen::Index>(g->vertices.size()), 3);
    for (size_t i = 0; i < g->vertices.size(); ++i) {
      f.vertices.row(static_cast<Eigen::Index>(i)) << g->vertices[i].x, g->vertices[i].y,
          g->vertices[i].z;
    }
    if (g->triangles.size() % 3 != 0) {
      throw BagError(
          fmt::format("{}: garment '{}' at {:.6f} s: {} triangle indices, not a multiple of 3",
                      path, f.garment, f.stamp, g->triangles.size()));
    }
    f.faces.resize(static_cast<Eigen::Index>(g->triangles.size() / 3), 3);
    for (size_t i = 0; i < g->triangles.size(); ++i) {
      f.faces.data()[i] = static_cast<int>(g->triangles[i]);
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace hood_cloth
