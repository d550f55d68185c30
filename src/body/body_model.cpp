#include "hood_cloth/body/body_model.h"

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include "hood_cloth/body/resource.h"
#include "hood_cloth/body/urdf_joint.h"

namespace hood_cloth {
namespace {

// urdfdom reports why parsing failed only through console_bridge and then returns null. This
// handler, installed for one parse, keeps the parsing thread's error messages for the
// exception and passes everything else (other threads' messages included) to the previous one.
class UrdfdomErrorCapture : public console_bridge::OutputHandler {
 public:
  UrdfdomErrorCapture()
      : previous_(console_bridge::getOutputHandler()), thread_(std::this_thread::get_id()) {
    console_bridge::useOutputHandler(this);
  }
  ~UrdfdomErrorCapture() override { console_bridge::useOutputHandler(previous_); }
  UrdfdomErrorCapture(const UrdfdomErrorCapture&) = delete;
  UrdfdomErrorCapture& operator=(const UrdfdomErrorCapture&) = delete;

  // Called by console_bridge under its own lock.
  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR &&
        std::this_thread::get_id() == thread_) {
      errors_.push_back({text, filename, line});
    } else if (previous_ != nullptr) {
      previous_->log(text, level, filename, line);
    }
  }

  std::string joined() const {
    if (errors_.empty()) return "urdfdom gave no reason";
    std::string out;
    for (const Message& m : errors_) out += (out.empty() ? "" : "; ") + m.text;
    return out;
  }

  // For a parse that succeeded in spite of errors: they are not lost.
  void forward() const {
    if (previous_ == nullptr) return;
    for (const Message& m : errors_) {
      previous_->log(m.text, console_bridge::CONSOLE_BRIDGE_LOG_ERROR, m.file, m.line);
    }
  }

 private:
  struct Message {
    std::string text;
    const char* file;
    int line;
  };
  console_bridge::OutputHandler* previous_;
  std::thread::id thread_;
  std::vector<Message> errors_;
};

// Output handlers are process-wide: parses take turns installing theirs.
std::mutex& urdf_parse_mutex() {
  static std::mutex m;
  return m;
}

// Appends `part` to `acc`, re-indexing its faces.
void append_mesh(TriMesh& acc, const TriMesh& part) {
  const Eigen::Index v0 = acc.vertices.rows(), f0 = acc.faces.rows();
  acc.vertices.conservativeResize(v0 + part.vertices.rows(), 3);
  acc.vertices.bottomRows(part.vertices.rows()) = part.vertices;
  acc.faces.conservativeResize(f0 + part.faces.rows(), 3);
  acc.faces.bottomRows(part.faces.rows()) = part.faces.array() + static_cast<int>(v0);
}

// urdfdom links a child to its parent before it checks the tree, so a joint loop (a link that
// is its own ancestor) leaves a cycle of shared pointers that is never freed, and a link with
// two parent joints is reported only vaguely. Checked here on the XML first.
void check_joint_tree(const TiXmlDocument& doc, const std::string& name) {
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return;                                          // urdfdom reports it
  std::map<std::string, std::pair<std::string, std::string>> parent_of;  // child -> (parent, joint)
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const TiXmlElement* parent = j->FirstChildElement("parent");
    const TiXmlElement* child = j->FirstChildElement("child");
    const char* parent_link = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* child_link = child != nullptr ? child->Attribute("link") : nullptr;
    if (parent_link == nullptr || child_link == nullptr) continue;  // urdfdom reports it
    const char* joint = j->Attribute("name");
    const std::string joint_name = joint != nullptr ? joint : "";
    const auto [it, fresh] = parent_of.try_emplace(child_link, parent_link, joint_name);
    if (!fresh) {
      throw UrdfError(fmt::format("{}: link '{}' is the child of two joints ('{}' and '{}')", name,
                                  child_link, it->second.second, joint_name));
    }
  }
  // With one parent per link, a loop shows up as a walk up the parents that comes back.
  for (const auto& [start, unused] : parent_of) {
    std::string link = start;
    for (size_t steps = 0; steps <= parent_of.size(); ++steps) {
      const auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second.first;
      if (link == start) {
        throw UrdfError(fmt::format("{}: the joints form a loop through link '{}' (joint '{}')",
                                    name, start, up->second.second));
      }
    }
  }
}

}  // namespace

// Turns a parsed urdfdom model into a BodyModel: link tree in topological order, movable
// joints, and every link's geometry merged into one mesh in the link frame.
class BodyModelBuilder {
 public:
  BodyModelBuilder(std::string urdf_name, const std::string& base_dir,
                   const BodyLoadOptions& options)
      : urdf_(std::move(urdf_name)),
        options_(options),
        resolver_(base_dir, options.package_paths) {}

  BodyModel build(const urdf::ModelInterface& model) {
    const urdf::LinkConstSharedPtr root = model.getRoot();
    if (!root) throw UrdfError(fmt::format("{}: no root link", urdf_));
    body_.name_ = model.getName();
    add_link(*root, -1);
    Eigen::Index num_vertices = 0, num_faces = 0;
    for (const TriMesh& m : link_meshes_) {
      num_vertices += m.vertices.rows();
      num_faces += m.faces.rows();
    }
    body_.local_vertices_.resize(num_vertices, 3);
    body_.faces_.resize(num_faces, 3);
    body_.vertex_link_.reserve(static_cast<size_t>(num_vertices));
    body_.link_vertex_begin_.assign(1, 0);
    Eigen::Index v = 0, f = 0;
    for (size_t i = 0; i < link_meshes_.size(); ++i) {
      const TriMesh& m = link_meshes_[i];
      body_.local_vertices_.middleRows(v, m.vertices.rows()) = m.vertices;
      body_.faces_.middleRows(f, m.faces.rows()) = m.faces.array() + static_cast<int>(v);
      v += m.vertices.rows();
      f += m.faces.rows();
      body_.vertex_link_.resize(static_cast<size_t>(v), static_cast<int>(i));
      body_.link_vertex_begin_.push_back(static_cast<int>(v));
    }
    return std::move(body_);
  }

 private:
  // Depth-first, so every link comes after its parent.
  void add_link(const urdf::Link& link, int parent) {
    const int index = static_cast<int>(body_.links_.size());
    BodyModel::Link entry;
    entry.parent = parent;
    if (parent >= 0) set_joint(*link.parent_joint, entry);
    body_.links_.push_back(entry);
    body_.link_names_.push_back(link.name);
    link_meshes_.push_back(link_geometry(link));
    for (const urdf::LinkSharedPtr& child : link.child_links) add_link(*child, index);
  }

  void set_joint(const urdf::Joint& joint, BodyModel::Link& entry) {
    const UrdfJoint read = read_urdf_joint(joint, urdf_);
    entry.origin = read.origin;
    if (!read.movable) return;
    entry.axis = read.axis;
    entry.prismatic = read.prismatic;
    entry.joint = static_cast<int>(body_.joints_.size());
    body_.joints_.push_back(read.joint);
  }

  // All elements of the preferred kind (collision or visual), each placed by its origin.
  TriMesh link_geometry(const urdf::Link& link) {
    TriMesh mesh;
    const bool collision =
        options_.prefer_collision ? !link.collision_array.empty() : link.visual_array.empty();
    const char* kind = collision ? "collision" : "visual";
    auto add = [&](const urdf::GeometrySharedPtr& geometry, const urdf::Pose& origin) {
      if (!geometry) return;
      TriMesh part = geometry_mesh(*geometry, link.name, kind);
      const Isometry t = urdf_pose_to_isometry(origin);
      for (Eigen::Index v = 0; v < part.vertices.rows(); ++v) {
        part.vertices.row(v) = (t * Vec3(part.vertices.row(v))).transpose();
      }
      append_mesh(mesh, part);
    };
    if (collision) {
      for (const urdf::CollisionSharedPtr& c : link.collision_array) add(c->geometry, c->origin);
    } else {
      for (const urdf::VisualSharedPtr& v : link.visual_array) add(v->geometry, v->origin);
    }
    return mesh;
  }

  TriMesh geometry_mesh(const urdf::Geometry& geometry, const std::string& link, const char* kind) {
    const std::string where = fmt::format("{}: link '{}': {} ", urdf_, link, kind);
    try {
      switch (geometry.type) {
        case urdf::Geometry::BOX: {
          const auto& box = dynamic_cast<const urdf::Box&>(geometry);
          return make_box(Vec3(box.dim.x, box.dim.y, box.dim.z));
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cyl = dynamic_cast<const urdf::Cylinder&>(geometry);
          return make_cylinder(cyl.radius, cyl.length, options_.primitive_segments);
        }
        case urdf::Geometry::SPHERE: {
          const auto& sphere = dynamic_cast<const urdf::Sphere&>(geometry);
          return make_sphere(sphere.radius, options_.primitive_segments);
        }
        case urdf::Geometry::MESH:
          return load_link_mesh(dynamic_cast<const urdf::Mesh&>(geometry), where);
      }
    } catch (const UrdfError&) {
      throw;
    } catch (const Error& e) {
      throw UrdfError(where + "geometry: " + e.what());
    }
    throw UrdfError(
        where + fmt::format("geometry has an unknown type {}", static_cast<int>(geometry.type)));
  }

  TriMesh load_link_mesh(const urdf::Mesh& mesh, const std::string& where) {
    const std::string what = fmt::format("{}mesh '{}': ", where, mesh.filename);
    std::string path;
    try {
      path = resolver_.resolve(mesh.filename);
    } catch (const ResourceError& e) {
      throw UrdfError(where + "mesh " + e.what());  // e.what() starts with the URI
    }
    const Vec3 scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
    if (!scale.allFinite() || (scale.array() == 0).any()) {
      throw UrdfError(what + fmt::format("scale must be finite and non-zero, got ({} {} {})",
                                         scale.x(), scale.y(), scale.z()));
    }
    // A uniform positive scale goes through load_mesh, so welding and area thresholds apply in
    // metres; any other is applied afterwards.
    const bool uniform = scale.x() > 0 && (scale.array() == scale.x()).all();
    MeshLoadOptions load;
    load.scale = uniform ? scale.x() : 1.0;
    // Robots reuse meshes (left and right fingers): load each file once per scale.
    auto [cached, fresh] = mesh_cache_.try_emplace({path, load.scale});
    if (fresh) {
      try {
        cached->second = load_mesh(path, load);
      } catch (const Error& e) {
        mesh_cache_.erase(cached);
        throw UrdfError(what + e.what());
      }
    }
    TriMesh out = cached->second;
    if (!uniform) {
      out.vertices = out.vertices * scale.asDiagonal();
      // A mirroring scale turns the surface inside out.
      if (scale.prod() < 0) out.faces.col(1).swap(out.faces.col(2));
    }
    return out;
  }

  std::string urdf_;
  const BodyLoadOptions& options_;
  ResourceResolver resolver_;
  BodyModel body_;
  std::vector<TriMesh> link_meshes_;                              // per link, in link order
  std::map<std::pair<std::string, double>, TriMesh> mesh_cache_;  // (file, scale) -> mesh
};

BodyModel BodyModel::from_urdf_file(const std::string& path, const BodyLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UrdfError(fmt::format("{}: cannot open the URDF file", path));
  std::ostringstream xml;
  xml << in.rdbuf();
  if (in.bad()) throw UrdfError(fmt::format("{}: cannot read the URDF file", path));
  return from_urdf_string(xml.str(), std::filesystem::path(path).parent_path().string(), path,
                          options);
}

BodyModel BodyModel::from_urdf_string(const std::string& xml, const std::string& base_dir,
                                      const std::string& name, const BodyLoadOptions& options) {
  if (options.primitive_segments < 3) {
    throw UrdfError(fmt::format("{}: primitive_segments must be >= 3, got {}", name,
                                options.primitive_segments));
  }
  // urdfdom drops tinyxml's error position: parse once here to report it.
  {
    TiXmlDocument doc;
    doc.Parse(xml.c_str());
    if (doc.Error()) {
      throw UrdfError(fmt::format("{}: malformed XML at line {}, column {}: {}", name,
                                  doc.ErrorRow(), doc.ErrorCol(), doc.ErrorDesc()));
    }
    check_joint_tree(doc, name);
  }
  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(urdf_parse_mutex());
    UrdfdomErrorCapture capture;
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {  // some urdfdom paths throw instead of logging
      throw UrdfError(fmt::format("{}: invalid URDF: {}", name, e.what()));
    }
    if (!model) throw UrdfError(fmt::format("{}: invalid URDF: {}", name, capture.joined()));
    capture.forward();
  }
  return BodyModelBuilder(name, base_dir, options).build(*model);
}

int BodyModel::joint_index(const std::string& name) const {
  const auto it = std::find_if(joints_.begin(), joints_.end(),
                               [&](const BodyJoint& j) { return j.name == name; });
  return it == joints_.end() ? -1 : static_cast<int>(it - joints_.begin());
}

int BodyModel::link_index(const std::string& name) const {
  const auto it = std::find(link_names_.begin(), link_names_.end(), name);
  return it == link_names_.end() ? -1 : static_cast<int>(it - link_names_.begin());
}

void BodyModel::check_inputs(const Eigen::VectorXd& q, const Isometry& root) const {
  if (q.size() != static_cast<Eigen::Index>(joints_.size())) {
    throw Error(fmt::format("body '{}': q has {} values, expected {} (one per movable joint)",
                            name_, q.size(), joints_.size()));
  }
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) {
      throw Error(
          fmt::format("body '{}': q[{}] (joint '{}') is {}", name_, i, joints_[i].name, q[i]));
    }
  }
  if (!root.matrix().allFinite()) {
    throw Error(fmt::format("body '{}': the root pose is not finite", name_));
  }
}

void BodyModel::link_poses(const Eigen::VectorXd& q, const Isometry& root,
                           std::vector<Isometry>& out) const {
  check_inputs(q, root);
  if (out.size() != links_.size()) out.resize(links_.size());
  for (size_t i = 0; i < links_.size(); ++i) {
    const Link& link = links_[i];
    if (link.parent < 0) {
      out[i] = root;
      continue;
    }
    Isometry t = out[link.parent] * link.origin;
    if (link.joint >= 0) {
      const double value = q[link.joint];
      if (link.prismatic) {
        t.translate(value * link.axis);
      } else {
        t.rotate(Eigen::AngleAxisd(value, link.axis));
      }
    }
    out[i] = t;
  }
}

std::vector<Isometry> BodyModel::link_poses(const Eigen::VectorXd& q, const Isometry& root) const {
  std::vector<Isometry> out;
  link_poses(q, root, out);
  return out;
}

void BodyModel::pose(const Eigen::VectorXd& q, const Isometry& root, Points& out) const {
  // Per thread, so that a shared BodyModel stays immutable and posing stays allocation-free.
  thread_local std::vector<Isometry> frames;
  link_poses(q, root, frames);
  if (out.rows() != local_vertices_.rows()) out.resize(local_vertices_.rows(), 3);
  for (size_t l = 0; l < links_.size(); ++l) {
    const Mat3 r = frames[l].linear();
    const Vec3 t = frames[l].translation();
    for (int v = link_vertex_begin_[l]; v < link_vertex_begin_[l + 1]; ++v) {
      out.row(v) = (r * local_vertices_.row(v).transpose() + t).transpose();
    }
  }
}

}  // namespace hood_cloth
