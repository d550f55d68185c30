// Bullet 3.24's classic soft body (btSoftBody in a btSoftRigidDynamicsWorld) as a cloth peer.
//
// Mapping (docs/peers.md): one soft-body node per garment vertex (the same order), the
// project's lumped masses per node, one link per mesh edge (stiffness kLST, a per-iteration
// fraction: Bullet has no modulus, so mu and lambda are not used), bending links between
// vertices two edges apart with kLST = clamp(bending / 1e-3 N m, 0.01, 1) (a monotone choice, not
// a derivation: Bullet has no bending modulus either). Pinned vertices have zero inverse mass and
// are moved to their frame's interpolated pose every substep. The body: one kinematic rigid body
// per link with geometry, its shape the convex hull of the link's mesh (Bullet's soft-rigid
// collision, SDF_RS, works on convex shapes only), moved along the interpolated link frame every
// substep. Friction kDF * 1 = the scene's friction coefficient. No self-collision (as the
// project's potential).
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>
#include <fmt/format.h>

#include <algorithm>

#include "hood_cloth/peers/peer.h"
#include "interpolate.h"

namespace hood_cloth::peers {
namespace {

btVector3 to_bt(const Vec3& v) {
  return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                   static_cast<btScalar>(v.z()));
}

btTransform to_bt(const Isometry& t) {
  const Eigen::Quaterniond q(t.rotation());
  return btTransform(btQuaternion(static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()),
                                  static_cast<btScalar>(q.z()), static_cast<btScalar>(q.w())),
                     to_bt(Vec3(t.translation())));
}

class BulletPeer final : public Peer {
 public:
  BulletPeer(const PeerScene& scene, const BulletOptions& options)
      : scene_(scene), options_(options) {
    validate(scene, "bullet");
    const auto fail = [&](const std::string& what) {
      throw PeerError(fmt::format("bullet peer: garment '{}': {}", scene.name, what));
    };
    if (options.substeps < 1 || options.position_iterations < 1) {
      fail("substeps and position_iterations must be >= 1");
    }
    if (!(options.stretch_stiffness > 0 && options.stretch_stiffness <= 1)) {
      fail(fmt::format("stretch_stiffness must be in (0, 1] (got {})", options.stretch_stiffness));
    }
    if (!(options.damping >= 0 && options.damping <= 1)) fail("damping must be in [0, 1]");
    if (!(options.margin > 0 && options.sdf_voxel > 0)) fail("margin and sdf_voxel must be > 0");

    config_ = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>();
    dispatcher_ = std::make_unique<btCollisionDispatcher>(config_.get());
    broadphase_ = std::make_unique<btDbvtBroadphase>();
    solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
    world_ = std::make_unique<btSoftRigidDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                        solver_.get(), config_.get());
    const btVector3 gravity(0, 0, static_cast<btScalar>(-scene.gravity));
    world_->setGravity(gravity);
    btSoftBodyWorldInfo& info = world_->getWorldInfo();
    info.m_gravity = gravity;
    info.air_density = 0;
    info.water_density = 0;
    info.m_sparsesdf.Initialize();
    info.m_sparsesdf.setDefaultVoxelsz(static_cast<btScalar>(options.sdf_voxel));
    info.m_sparsesdf.Reset();

    // The cloth: nodes in the garment's vertex order.
    const Eigen::Index n = scene.rest.vertices.rows();
    std::vector<btScalar> vertices(static_cast<size_t>(3 * n));
    for (Eigen::Index v = 0; v < n; ++v) {
      for (int k = 0; k < 3; ++k) {
        vertices[static_cast<size_t>(3 * v + k)] = static_cast<btScalar>(scene.rest.vertices(v, k));
      }
    }
    std::vector<int> triangles(scene.rest.faces.data(),
                               scene.rest.faces.data() + scene.rest.faces.size());
    soft_.reset(btSoftBodyHelpers::CreateFromTriMesh(info, vertices.data(), triangles.data(),
                                                     static_cast<int>(scene.rest.faces.rows())));
    if (soft_->m_nodes.size() != n) {
      fail(fmt::format("Bullet made {} nodes of {} vertices (a vertex on no triangle?)",
                       soft_->m_nodes.size(), n));
    }
    btSoftBody::Material* stretch = soft_->m_materials[0];
    stretch->m_kLST = static_cast<btScalar>(options.stretch_stiffness);
    stretch->m_kAST = stretch->m_kVST = 1;
    btSoftBody::Material* bend = soft_->appendMaterial();
    bend_stiffness_ = std::clamp(scene.material.bending / 1e-3, 0.01, 1.0);
    bend->m_kLST = static_cast<btScalar>(bend_stiffness_);
    bend->m_kAST = bend->m_kVST = 1;
    soft_->generateBendingConstraints(2, bend);
    btSoftBody::Config& cfg = soft_->m_cfg;
    cfg.piterations = options.position_iterations;
    cfg.kDP = static_cast<btScalar>(options.damping);
    cfg.kDF = static_cast<btScalar>(scene.friction);
    cfg.kMT = 0;
    cfg.collisions = btSoftBody::fCollision::SDF_RS;
    soft_->getCollisionShape()->setMargin(static_cast<btScalar>(options.margin));
    const std::vector<double> mass = lumped_masses(scene.rest, scene.material.area_density);
    for (Eigen::Index v = 0; v < n; ++v) {
      soft_->setMass(static_cast<int>(v), static_cast<btScalar>(mass[static_cast<size_t>(v)]));
    }
    for (const PeerPin& pin : scene.pins) {
      for (const int v : pin.vertices) soft_->setMass(v, 0);
    }
    soft_->setActivationState(DISABLE_DEACTIVATION);
    world_->addSoftBody(soft_.get());

    // The body: kinematic convex hulls.
    for (const PeerBodyPart& part : scene.body) {
      auto hull = std::make_unique<btConvexHullShape>();
      for (Eigen::Index v = 0; v < part.mesh.vertices.rows(); ++v) {
        hull->addPoint(to_bt(Vec3(part.mesh.vertices.row(v).transpose())), false);
      }
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      hull->setMargin(static_cast<btScalar>(options.margin));
      auto motion = std::make_unique<btDefaultMotionState>(
          to_bt(scene.rest_frames[static_cast<size_t>(part.frame)]));
      btRigidBody::btRigidBodyConstructionInfo ci(0, motion.get(), hull.get());
      ci.m_friction = 1;
      auto body = std::make_unique<btRigidBody>(ci);
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      world_->addRigidBody(body.get());
      parts_.push_back({part.frame, std::move(hull), std::move(motion), std::move(body)});
    }
    frames_ = scene.rest_frames;
    x_ = scene.rest.vertices;
  }

  ~BulletPeer() override {
    for (auto& p : parts_) world_->removeRigidBody(p.body.get());
    world_->removeSoftBody(soft_.get());
  }

  std::string method() const override { return "bullet"; }

  const Points& step(const std::vector<Isometry>& next) override {
    check_step_frames("bullet", scene_, next.size(), frames_.size());
    const int substeps = options_.substeps;
    const double h = scene_.dt / substeps;
    std::vector<Isometry> now(frames_.size());
    for (int s = 1; s <= substeps; ++s) {
      const double a = static_cast<double>(s) / substeps;
      for (size_t f = 0; f < frames_.size(); ++f) now[f] = interpolate(frames_[f], next[f], a);
      for (auto& p : parts_) p.motion->setWorldTransform(to_bt(now[static_cast<size_t>(p.frame)]));
      // Pinned nodes (zero inverse mass) reach their targets in the substep's prediction.
      for (const PeerPin& pin : scene_.pins) {
        const Isometry& t = now[static_cast<size_t>(pin.frame)];
        for (size_t i = 0; i < pin.vertices.size(); ++i) {
          btSoftBody::Node& node = soft_->m_nodes[pin.vertices[i]];
          const Vec3 target = t * Vec3(pin.local.row(static_cast<Eigen::Index>(i)).transpose());
          node.m_v = (to_bt(target) - node.m_x) / static_cast<btScalar>(h);
        }
      }
      world_->stepSimulation(static_cast<btScalar>(h), 0, static_cast<btScalar>(h));
    }
    frames_ = next;
    for (Eigen::Index v = 0; v < x_.rows(); ++v) {
      const btVector3& p = soft_->m_nodes[static_cast<int>(v)].m_x;
      x_.row(v) << p.x(), p.y(), p.z();
    }
    return x_;
  }

  const Points& positions() const override { return x_; }

  std::string setup() const override {
    return fmt::format(
        "Bullet 3.24 btSoftBody (float): {} substeps of {:.3g} ms, {} position iterations, "
        "edge links kLST {}, bending links (distance 2) kLST {:.3g}, kDP {}, kDF {}, margin {} "
        "m, body: {} kinematic convex hulls, SDF voxel {} m",
        options_.substeps, 1e3 * scene_.dt / options_.substeps, options_.position_iterations,
        options_.stretch_stiffness, bend_stiffness_, options_.damping, scene_.friction,
        options_.margin, parts_.size(), options_.sdf_voxel);
  }

 private:
  struct Part {
    int frame;
    std::unique_ptr<btConvexHullShape> shape;
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
  };
  PeerScene scene_;
  BulletOptions options_;
  double bend_stiffness_ = 0;
  std::unique_ptr<btSoftBodyRigidBodyCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btSoftRigidDynamicsWorld> world_;
  std::unique_ptr<btSoftBody> soft_;  // added to world_ last; removed in the destructor
  std::vector<Part> parts_;
  std::vector<Isometry> frames_;  // the frames at the current state
  Points x_;
};

}  // namespace

std::unique_ptr<Peer> make_bullet_peer(const PeerScene& scene, const BulletOptions& options) {
  return std::make_unique<BulletPeer>(scene, options);
}

}  // namespace hood_cloth::peers
