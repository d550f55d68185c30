// MuJoCo 2.2.2's composite cloth as a cloth peer.
//
// MuJoCo 2.2's `<composite type="cloth">` is a rectangular grid of bodies in a kinematic tree
// (the centre row, and a column from each of its nodes), each body on a 2-DOF universal joint to
// its parent at one spacing (rigid along the tree; the joints also turn in the cloth's plane),
// the grid's other neighbours held by tendons with equality constraints, one sphere geom per
// node. We add the composite's shear tendons (one diagonal per cell): without them the grid
// shears freely in its plane (a hanging towel falls apart into rhombi), and set the tendons'
// solreffix to 0.004 s (MuJoCo's default 0.02 s stretches a hanging cloth). So: only a flat
// rectangular garment can be a composite cloth, with one spacing for both sides and
// the same mass at every node. Mapping (docs/peers.md): the grid spans the garment's rectangle
// with about its vertex count of nodes (odd counts, root at the centre), node mass = the garment's
// mass / nodes, the main joints' stiffness = the bending modulus (N m/rad: a chain of spacing h
// over a strip of width h has energy B theta^2 / 2 per joint for the plate's B kappa^2 / 2), mu
// and lambda not used. The garment's vertices are read bilinearly from the grid at their rest
// (u, v). Pins: the grid node nearest each pinned vertex is held to a mocap body following its
// frame by a `connect` equality (soft, solref 0.004 1). The body: one mocap body per link with
// a mesh geom of the link's vertices; MuJoCo 2.2 collides with the convex hull of a mesh. No
// self-collision (contype/conaffinity; as the project's potential).
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "hood_cloth/peers/peer.h"
#include "interpolate.h"

namespace hood_cloth::peers {
namespace {

std::string vec(const Vec3& v) { return fmt::format("{:.9g} {:.9g} {:.9g}", v.x(), v.y(), v.z()); }

std::string quat(const Isometry& t) {
  const Eigen::Quaterniond q(t.rotation());
  return fmt::format("{:.12g} {:.12g} {:.12g} {:.12g}", q.w(), q.x(), q.y(), q.z());
}

// mjtNums of MuJoCo's stack for a grid of `nodes` bodies (2 DOFs each): room for a dense
// nv x nv matrix, several times, whatever the solver needs (pages never touched cost nothing).
long stack_size(int nodes) {
  const long nv = 2L * nodes + 6;
  return 16 * nv * nv + 5000000;
}

// Constraint rows (njmax): MuJoCo 2.2 allocates njmax x njmax (efc_AR) and njmax x nv arrays,
// so this stays near what the grid can use: two tendon equalities (main, shear) per node at
// most, 3 rows per pinned node, and with a body a contact (pyramid, 4 rows) at every node.
int constraint_rows(int nodes, bool body) { return 2 * nodes + (body ? 4 * nodes : 0) + 500; }

int odd_count(double length, double spacing) {
  int n = static_cast<int>(std::lround(length / spacing)) + 1;
  if (n % 2 == 0) n += (length / spacing + 1 > n) ? 1 : -1;
  return std::max(3, n);
}

class MujocoPeer final : public Peer {
 public:
  MujocoPeer(const PeerScene& scene, const MujocoOptions& options)
      : scene_(scene), options_(options) {
    validate(scene, "mujoco");
    const auto fail = [&](const std::string& what) {
      throw PeerError(fmt::format("mujoco peer: garment '{}': {}", scene.name, what));
    };
    if (options.substeps < 1) fail("substeps must be >= 1");
    if (options.solver != "Newton" && options.solver != "CG" && options.solver != "PGS") {
      fail(fmt::format("solver must be Newton, CG or PGS (got '{}')", options.solver));
    }
    if (!(options.tendon_timeconst > 0)) fail("tendon_timeconst must be > 0");
    if (!(options.geom_radius > 0 && options.joint_damping >= 0)) {
      fail("geom_radius must be > 0 and joint_damping >= 0");
    }
    const std::optional<FlatRectangle> rectangle = fit_flat_rectangle(scene.rest);
    if (!rectangle) {
      fail(
          "not a flat rectangle: MuJoCo 2.2's composite cloth is a rectangular grid only (a "
          "closed or curved garment has no composite equivalent)");
    }
    const Points& rest = scene.rest.vertices;
    u_ = rectangle->u;
    v_ = rectangle->v;
    origin_ = rectangle->centre;
    const double lu = rectangle->length_u, lv = rectangle->length_v;
    const double n_target = static_cast<double>(rest.rows());
    const double h0 = std::sqrt(lu * lv / n_target);
    nu_ = odd_count(lu, h0);
    spacing_ = lu / (nu_ - 1);
    nv_ = odd_count(lv, spacing_);
    if (spacing_ <= 2 * options.geom_radius) {
      fail(fmt::format("grid spacing {:.4g} m is not larger than the node spheres' diameter",
                       spacing_));
    }

    // Pins: the grid node nearest each pinned vertex.
    for (size_t p = 0; p < scene.pins.size(); ++p) {
      for (const int v : scene.pins[p].vertices) {
        const Vec3 x = rest.row(v).transpose() - origin_;
        const int i =
            std::clamp(static_cast<int>(std::lround(x.dot(u_) / spacing_)) + nu_ / 2, 0, nu_ - 1);
        const int j =
            std::clamp(static_cast<int>(std::lround(x.dot(v_) / spacing_)) + nv_ / 2, 0, nv_ - 1);
        const bool taken = std::any_of(pinned_.begin(), pinned_.end(),
                                       [&](const PinnedNode& q) { return q.i == i && q.j == j; });
        if (!taken) pinned_.push_back({i, j, static_cast<int>(p)});
      }
    }

    // The model.
    const std::vector<double> mass = lumped_masses(scene.rest, scene.material.area_density);
    double total = 0;
    for (const double m : mass) total += m;
    const double node_mass = total / (nu_ * nv_);
    const bool body = !scene.body.empty();
    std::ostringstream xml;
    xml << "<mujoco model=\"hood_cloth_peer\">\n";
    xml << fmt::format(
        "  <option timestep=\"{:.9g}\" gravity=\"0 0 {:.9g}\" solver=\"{}\"/>\n"
        "  <size njmax=\"{}\" nconmax=\"{}\" nstack=\"{}\"/>\n",
        scene.dt / options.substeps, -scene.gravity, options.solver,
        constraint_rows(nu_ * nv_, body), body ? nu_ * nv_ + 100 : 10, stack_size(nu_ * nv_));
    xml << "  <asset>\n";
    for (size_t b = 0; b < scene.body.size(); ++b) {
      xml << fmt::format("    <mesh name=\"part{}\" vertex=\"", b);
      const Points& pv2 = scene.body[b].mesh.vertices;
      for (Eigen::Index v = 0; v < pv2.rows(); ++v) {
        xml << vec(pv2.row(v).transpose()) << (v + 1 < pv2.rows() ? " " : "");
      }
      xml << "\"/>\n";
    }
    xml << "  </asset>\n  <worldbody>\n";
    for (size_t b = 0; b < scene.body.size(); ++b) {
      const Isometry& t = scene.rest_frames[static_cast<size_t>(scene.body[b].frame)];
      xml << fmt::format(
          "    <body name=\"part{}\" mocap=\"true\" pos=\"{}\" quat=\"{}\">\n"
          "      <geom type=\"mesh\" mesh=\"part{}\" contype=\"0\" conaffinity=\"1\" "
          "friction=\"{:.6g} 0.005 0.0001\" solref=\"0.004 1\"/>\n    </body>\n",
          b, vec(t.translation()), quat(t), b, scene.friction);
    }
    for (size_t p = 0; p < scene.pins.size(); ++p) {
      const Isometry& t = scene.rest_frames[static_cast<size_t>(scene.pins[p].frame)];
      xml << fmt::format("    <body name=\"pin{}\" mocap=\"true\" pos=\"{}\" quat=\"{}\"/>\n", p,
                         vec(t.translation()), quat(t));
    }
    xml << fmt::format(
        "    <body name=\"B{}_{}\" pos=\"{}\" xyaxes=\"{} {}\">\n      <freejoint/>\n"
        "      <composite type=\"cloth\" count=\"{} {} 1\" spacing=\"{:.9g}\" "
        "flatinertia=\"0.01\">\n"
        "        <joint kind=\"main\" damping=\"{:.6g}\" stiffness=\"{:.6g}\"/>\n"
        "        <tendon kind=\"main\" solreffix=\"{:.6g} 1\"/>\n"
        "        <tendon kind=\"shear\" solreffix=\"{:.6g} 1\"/>\n"
        "        <geom type=\"sphere\" size=\"{:.6g}\" mass=\"{:.9g}\" contype=\"1\" "
        "conaffinity=\"0\" friction=\"{:.6g} 0.005 0.0001\" solref=\"0.004 1\"/>\n"
        "      </composite>\n    </body>\n",
        nu_ / 2, nv_ / 2, vec(origin_), vec(u_), vec(v_), nu_, nv_, spacing_, options.joint_damping,
        scene.material.bending, options.tendon_timeconst, options.tendon_timeconst,
        options.geom_radius, node_mass, scene.friction);
    xml << "  </worldbody>\n";
    if (!pinned_.empty()) {
      xml << "  <equality>\n";
      for (const PinnedNode& q : pinned_) {
        xml << fmt::format(
            "    <connect body1=\"B{}_{}\" body2=\"pin{}\" anchor=\"0 0 0\" "
            "solref=\"0.004 1\"/>\n",
            q.i, q.j, q.pin);
      }
      xml << "  </equality>\n";
    }
    xml << "</mujoco>\n";
    xml_ = xml.str();

    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "hood_cloth_peer.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml_.size())) != 0) {
      fail("cannot make MuJoCo's in-memory model file");
    }
    const int index = mj_findFileVFS(vfs.get(), file);
    std::memcpy(vfs->filedata[index], xml_.data(), xml_.size());
    char error[1000] = "";
    model_.reset(mj_loadXML(file, vfs.get(), error, sizeof(error)));
    mj_deleteVFS(vfs.get());
    if (model_ == nullptr) fail(fmt::format("MuJoCo rejected the model: {}", error));
    data_.reset(mj_makeData(model_.get()));
    mj_kinematics(model_.get(), data_.get());

    // Grid nodes' bodies and the mocap indices.
    node_body_.resize(static_cast<size_t>(nu_ * nv_));
    for (int i = 0; i < nu_; ++i) {
      for (int j = 0; j < nv_; ++j) {
        const int id = mj_name2id(model_.get(), mjOBJ_BODY, fmt::format("B{}_{}", i, j).c_str());
        if (id < 0) fail(fmt::format("MuJoCo's composite has no body B{}_{}", i, j));
        node_body_[static_cast<size_t>(i * nv_ + j)] = id;
      }
    }
    for (size_t b = 0; b < scene.body.size(); ++b) {
      part_mocap_.push_back(model_->body_mocapid[mj_name2id(model_.get(), mjOBJ_BODY,
                                                            fmt::format("part{}", b).c_str())]);
    }
    for (size_t p = 0; p < scene.pins.size(); ++p) {
      pin_mocap_.push_back(model_->body_mocapid[mj_name2id(model_.get(), mjOBJ_BODY,
                                                           fmt::format("pin{}", p).c_str())]);
    }
    // The garment's vertices: bilinear weights over the grid at their rest (u, v).
    weights_.resize(static_cast<size_t>(rest.rows()));
    for (Eigen::Index v = 0; v < rest.rows(); ++v) {
      const Vec3 x = rest.row(v).transpose() - origin_;
      const double s = std::clamp(x.dot(u_) / spacing_ + nu_ / 2, 0.0, nu_ - 1.0);
      const double t = std::clamp(x.dot(v_) / spacing_ + nv_ / 2, 0.0, nv_ - 1.0);
      const int i0 = std::min(static_cast<int>(s), nu_ - 2),
                j0 = std::min(static_cast<int>(t), nv_ - 2);
      weights_[static_cast<size_t>(v)] = {i0, j0, s - i0, t - j0};
    }
    frames_ = scene.rest_frames;
    x_.resize(rest.rows(), 3);
    read_positions();
    // The grid as MuJoCo compiled it must sit where the mapping assumes.
    double worst = 0;
    for (int i = 0; i < nu_; ++i) {
      for (int j = 0; j < nv_; ++j) {
        const Vec3 expect = origin_ + (i - nu_ / 2) * spacing_ * u_ + (j - nv_ / 2) * spacing_ * v_;
        worst = std::max(worst, (node(i, j) - expect).norm());
      }
    }
    if (worst > 1e-6) {
      fail(fmt::format("MuJoCo's grid is off the expected layout by {:.3g} m", worst));
    }
  }

  std::string method() const override { return "mujoco"; }

  const Points& step(const std::vector<Isometry>& next) override {
    check_step_frames("mujoco", scene_, next.size(), frames_.size());
    const int substeps = options_.substeps;
    const auto place = [&](int mocap, const Isometry& t) {
      const Eigen::Quaterniond q(t.rotation());
      for (int k = 0; k < 3; ++k) data_->mocap_pos[3 * mocap + k] = t.translation()(k);
      data_->mocap_quat[4 * mocap + 0] = q.w();
      data_->mocap_quat[4 * mocap + 1] = q.x();
      data_->mocap_quat[4 * mocap + 2] = q.y();
      data_->mocap_quat[4 * mocap + 3] = q.z();
    };
    for (int s = 1; s <= substeps; ++s) {
      const double a = static_cast<double>(s) / substeps;
      for (size_t b = 0; b < scene_.body.size(); ++b) {
        const auto f = static_cast<size_t>(scene_.body[b].frame);
        place(part_mocap_[b], interpolate(frames_[f], next[f], a));
      }
      for (size_t p = 0; p < scene_.pins.size(); ++p) {
        const auto f = static_cast<size_t>(scene_.pins[p].frame);
        place(pin_mocap_[p], interpolate(frames_[f], next[f], a));
      }
      const int resets = data_->warning[mjWARN_BADQACC].number;
      mj_step(model_.get(), data_.get());
      // MuJoCo resets the state on a bad acceleration (diverged): report it as NaN from here on.
      if (data_->warning[mjWARN_BADQACC].number != resets) diverged_ = true;
    }
    frames_ = next;
    mj_kinematics(model_.get(), data_.get());
    read_positions();
    return x_;
  }

  const Points& positions() const override { return x_; }

  std::string diagnostics() const override {
    return fmt::format("largest strain of the grid's own neighbour distances {:.1f}%",
                       100 * grid_strain_);
  }

  std::string setup() const override {
    return fmt::format(
        "MuJoCo {} composite cloth: {} x {} grid ({} nodes for {} vertices) of spacing {:.4g} m, "
        "{} substeps of {:.3g} ms ({} solver), node mass {:.4g} kg, main-joint stiffness {:.3g} "
        "N m/rad, damping {:.3g}, tendon solreffix {:.3g} s, {} pinned nodes (connect equalities "
        "to mocap frames), body: {} mocap "
        "mesh geoms (convex hulls); {} DOFs, {} tendons, {} equality constraints",
        mj_versionString(), nu_, nv_, nu_ * nv_, scene_.rest.vertices.rows(), spacing_,
        options_.substeps, 1e3 * scene_.dt / options_.substeps, options_.solver,
        model_->body_mass[node_body_.front()], scene_.material.bending, options_.joint_damping,
        options_.tendon_timeconst, pinned_.size(), scene_.body.size(), model_->nv, model_->ntendon,
        model_->neq);
  }

 private:
  struct PinnedNode {
    int i, j, pin;
  };
  struct Weight {
    int i0, j0;
    double s, t;
  };
  Vec3 node(int i, int j) const {
    const mjtNum* p = data_->xpos + 3 * node_body_[static_cast<size_t>(i * nv_ + j)];
    return Vec3(p[0], p[1], p[2]);
  }
  void read_positions() {
    if (diverged_) {
      x_.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    // The grid's own strain (neighbour distances along both axes against the spacing): the
    // garment's edges are read through the bilinear map, which shortens edges across a fold.
    for (int i = 0; i < nu_; ++i) {
      for (int j = 0; j < nv_; ++j) {
        if (i + 1 < nu_) {
          grid_strain_ =
              std::max(grid_strain_, std::abs((node(i + 1, j) - node(i, j)).norm() / spacing_ - 1));
        }
        if (j + 1 < nv_) {
          grid_strain_ =
              std::max(grid_strain_, std::abs((node(i, j + 1) - node(i, j)).norm() / spacing_ - 1));
        }
      }
    }
    for (Eigen::Index v = 0; v < x_.rows(); ++v) {
      const Weight& w = weights_[static_cast<size_t>(v)];
      const Vec3 p = (1 - w.s) * (1 - w.t) * node(w.i0, w.j0) +
                     w.s * (1 - w.t) * node(w.i0 + 1, w.j0) +
                     (1 - w.s) * w.t * node(w.i0, w.j0 + 1) + w.s * w.t * node(w.i0 + 1, w.j0 + 1);
      x_.row(v) = p.transpose();
    }
  }

  PeerScene scene_;
  MujocoOptions options_;
  Vec3 origin_ = Vec3::Zero(), u_ = Vec3::UnitX(), v_ = Vec3::UnitY();
  int nu_ = 0, nv_ = 0;
  double spacing_ = 0;
  std::vector<PinnedNode> pinned_;
  std::string xml_;
  std::unique_ptr<mjModel, void (*)(mjModel*)> model_{nullptr, mj_deleteModel};
  std::unique_ptr<mjData, void (*)(mjData*)> data_{nullptr, mj_deleteData};
  std::vector<int> node_body_, part_mocap_, pin_mocap_;
  std::vector<Weight> weights_;
  std::vector<Isometry> frames_;
  bool diverged_ = false;
  double grid_strain_ = 0;
  Points x_;
};

}  // namespace

std::unique_ptr<Peer> make_mujoco_peer(const PeerScene& scene, const MujocoOptions& options) {
  return std::make_unique<MujocoPeer>(scene, options);
}

}  // namespace hood_cloth::peers
