// The incremental potential of one implicit Euler step, term by term, with value, gradient and
// (PSD-projected) sparse Hessian, in double precision. Method doc, section 4.
#pragma once

#include <Eigen/Sparse>

#include <vector>

#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {

/// The body at the two ends of a step: same topology, positions at t and t+1 (world, m).
struct BodyFrames {
  const Points* at_t = nullptr;  ///< may be null: no body
  const Points* at_next = nullptr;
  const Triangles* faces = nullptr;
  const TriangleBVH* bvh_at_t = nullptr;  ///< built/refitted on *at_t by the caller
};

/// Everything one step needs besides the unknown next positions.
struct StepInputs {
  const Points* x_prev = nullptr;  ///< garment at t-1 (m)
  const Points* x_curr = nullptr;  ///< garment at t (m)
  BodyFrames body;
  const Points* pin_targets =
      nullptr;             ///< N x 3 (only pinned rows read); null: pins stay at x_curr
  double dt = 1.0 / 30.0;  ///< s
};

/// Energy of each term at one configuration (J).
struct EnergyTerms {
  double stretch = 0, bend = 0, gravity = 0, inertia = 0, collision = 0, friction = 0;
  double total() const { return stretch + bend + gravity + inertia + collision + friction; }
  /// The term with index `term` (IncrementalPotential::Term order); throws PhysicsError for an
  /// index out of range.
  double& operator[](int term);
  double operator[](int term) const;
};

/// Contact of one garment vertex with the body, found at time t and frozen for the step.
struct Contact {
  int vertex = -1;
  int face = -1;
  Vec3 barycentric = Vec3::Zero();  ///< of the closest point at t, reused at t+1
  bool friction = false;            ///< signed distance at t within friction_radius
  Vec3 point_t = Vec3::Zero();      ///< c_t: closest point on the face at t (m)
  Vec3 point_next = Vec3::Zero();   ///< c_{t+1}: same barycentric point on the face at t+1 (m)
  Vec3 normal_next = Vec3::Zero();  ///< n: unit normal of the face at t+1 (outward)
  double distance_t = 0;            ///< signed distance of x_t to the face's plane at t (m)
};

/// The Hessian restricted to the free (non-pinned) DOFs of one garment: a lower-triangular sparse
/// matrix (3 * num_free square, free vertices in index order, x,y,z per vertex) whose pattern is
/// fixed for the garment (every stretch triangle, bending hinge and vertex block), and the value
/// slot of every element-matrix entry, precomputed so that assembly allocates and searches
/// nothing. Built once per garment by build().
struct FreeHessianPattern {
  const ClothModel* cloth = nullptr;  ///< what it was built for
  std::vector<int> free_index;        ///< N: rank of the vertex among the free ones, -1 pinned
  int num_free = 0;                   ///< free vertices
  Eigen::SparseMatrix<double> lower;  ///< the matrix (lower triangle, compressed)
  /// Value slots in lower.valuePtr(), -1 where the entry is pinned or in the upper triangle:
  /// 81 per face (9x9, column-major), 144 per hinge (12x12), 9 per vertex (3x3).
  std::vector<int> stretch_slots, bend_slots, vertex_slots;
  std::vector<int> diagonal_slots;  ///< 3 * num_free: slot of each diagonal entry
  /// Scratch of a multi-threaded assembly: one partial sum of the values per helper thread.
  std::vector<std::vector<double>> thread_values;
  /// Builds the pattern of `cloth` (which must outlive it).
  static FreeHessianPattern build(const ClothModel& cloth);
};

/// L(x) = E_stretch + E_bend + E_gravity + E_inertia + E_collision + E_friction for x = x_{t+1}:
///  - stretch: sum_f A_f h psi(F_f), StVK psi = mu |G|^2 + lambda/2 tr(G)^2, G = (F^T F - I)/2;
///  - bend: sum over hinges k_bend l^2 / (4 (A0 + A1)) theta^2 / 2, l the current edge length,
///    theta = atan2(e_hat . (n0 x n1), n0 . n1) the signed angle between the face normals;
///  - gravity: sum m g z; inertia: sum m |x - (2 x_t - x_{t-1})|^2 / (2 dt^2);
///  - collision: w sum max(eps - d, 0)^3, d = n . (x - c_{t+1}) against the contact face's plane
///    at t+1 (contact face = nearest body face of x_t, frozen at prepare());
///  - friction, contacts with signed distance at t <= friction_radius: mu_k m g
///    (sqrt(|s_T|^2 + delta^2) - delta), s_T = (I - n n^T) ((x - x_t) - (c_{t+1} - c_t)).
/// Every vertex contributes, pinned ones included (their terms are constants for a solver that
/// keeps them fixed). prepare() freezes the contacts of the step; value/gradient/hessian then
/// evaluate at any x (N x 3, m). The cloth model must outlive the potential. Not thread-safe per
/// instance.
class IncrementalPotential {
 public:
  /// Term indices of term_value() & co., in EnergyTerms order.
  enum Term : int {
    kStretch = 0,
    kBend = 1,
    kGravity = 2,
    kInertia = 3,
    kCollision = 4,
    kFriction = 5
  };
  static constexpr int kNumTerms = 6;
  /// "stretch", "bend", ...; throws PhysicsError for an index out of range.
  static const char* term_name(int term);

  /// Throws PhysicsError when `params` are invalid.
  IncrementalPotential(const ClothModel& cloth, const PhysicsParams& params);

  /// Sets the step's inputs (the pointed-to arrays must stay alive and unchanged while the
  /// potential is evaluated) and finds the contacts: the nearest body face of every x_t within
  /// contact_search_radius, skipping faces degenerate at t+1. Throws PhysicsError on null or
  /// mismatched sizes, non-finite positions, dt not > 0, or a body without bvh_at_t.
  void prepare(const StepInputs& inputs);

  /// Value (J); per-term breakdown into `terms` when given. Throws PhysicsError when x is not
  /// N x 3 or prepare() was not called.
  double value(const Points& x, EnergyTerms* terms = nullptr) const;
  /// Value and gradient (3N, vertex-major x0,y0,z0,x1,...), J and J/m.
  double gradient(const Points& x, Eigen::VectorXd& grad) const;
  /// Sparse 3N x 3N Hessian (J/m^2, both triangles); `project_psd` projects each stretch and
  /// bend element's block onto the positive semi-definite cone (eigen-decomposition, negative
  /// eigenvalues clamped to 0; blocks certified PSD to 1e-11 of their largest entry by a
  /// Cholesky test are kept as they are). The per-vertex blocks (inertia, collision, friction)
  /// are PSD by construction. Returns the value.
  double hessian(const Points& x, Eigen::SparseMatrix<double>& hess, bool project_psd) const;

  /// Writes the Hessian restricted to the free DOFs into `pattern.lower` (built for this
  /// potential's cloth); single-threaded it allocates nothing. `threads` > 1 splits the
  /// stretch and bend elements over that many threads (the caller's included), each summing into
  /// its own buffer; the buffers are added in a fixed order, so the result is deterministic for a
  /// given thread count (and differs from the single-threaded one by rounding only). Throws
  /// PhysicsError on a pattern of another cloth or threads < 1.
  void assemble_free_hessian(const Points& x, FreeHessianPattern& pattern, bool project_psd,
                             int threads = 1) const;

  /// The per-term functions, for tests (finite differences) and the trainer's cross-test.
  double term_value(int term, const Points& x) const;
  /// Adds the term's gradient into `grad` (resized to 3N and zeroed when of another size).
  void term_gradient(int term, const Points& x, Eigen::VectorXd& grad) const;
  /// Appends the term's Hessian entries (full symmetric element blocks, 3N indexing).
  void term_hessian(int term, const Points& x, std::vector<Eigen::Triplet<double>>& out,
                    bool project_psd) const;

  /// Sets the pinned rows of `x` (N x 3) to the step's pin targets (x_curr where none given).
  void apply_pins(Points& x) const;

  /// Contact refresh (an extension of the method's contact set, for the Newton reference): for
  /// every free vertex of `x_next` (N x 3, m; a solution of this step) inside the body at t+1
  /// (negative signed distance to the nearest face, within contact_search_radius) while that face
  /// is none of the vertex's contact faces, adds a contact with that face (its plane at t+1, no
  /// friction; the penalty then acts within collision_eps of it as for any contact), so a
  /// body part that swept into the cloth within the step, behind the face nearest at t, pushes
  /// it out when the step is solved again. `bvh_next` must be built (or refitted) on
  /// inputs().body.at_next and its faces. Returns the number of contacts added (0 without a
  /// body). Throws PhysicsError when prepare() was not called, x_next is not N x 3 or `bvh_next`
  /// does not match the body at t+1.
  int add_contacts_at_next(const Points& x_next, const TriangleBVH& bvh_next);

  bool prepared() const { return prepared_; }
  const StepInputs& inputs() const { return inputs_; }
  const std::vector<Contact>& contacts() const { return contacts_; }
  const ClothModel& cloth() const { return cloth_; }
  const PhysicsParams& params() const { return params_; }
  /// Changing the parameters takes effect at once, except friction_radius and
  /// contact_search_radius, which act at the next prepare().
  PhysicsParams& mutable_params() { return params_; }

 private:
  void check_x(const Points& x, const char* where) const;
  const ClothModel& cloth_;
  PhysicsParams params_;
  StepInputs inputs_;
  bool prepared_ = false;
  Points inertia_target_;  // 2 x_t - x_{t-1}
  std::vector<Contact> contacts_;
};

}  // namespace hood_cloth
