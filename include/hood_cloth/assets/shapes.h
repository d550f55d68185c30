// Smooth closed solids (tapered capsules, ellipsoids) for the mannequin's links, the mass
// properties of closed meshes, and the row-by-row triangulation the garments are built with.
// Units are metres, kilograms; frames as each function says.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth::assets {

/// A tapered capsule: the convex hull of a sphere of radius radius0 at the origin and one of
/// radius radius1 at (0, 0, length) ("canonical" frame), then scaled by `scale` (per axis,
/// about the origin) and placed by `placement` (canonical -> link frame). length = 0 with equal
/// radii is a sphere, so an ellipsoid is a unit sphere scaled by its semi-axes. The solid is
/// convex (scaling and rigid motion keep convexity).
struct CapsuleShape {
  double length = 0;                          ///< m, distance of the sphere centres (canonical)
  double radius0 = 0;                         ///< m, sphere at the origin
  double radius1 = 0;                         ///< m, sphere at (0, 0, length)
  Vec3 scale = Vec3::Ones();                  ///< per-axis scale applied to the canonical solid
  Isometry placement = Isometry::Identity();  ///< canonical (scaled) frame -> link frame

  /// Throws Error naming `name` when a size is not finite and > 0 (length may be 0), or when
  /// one sphere contains the other (|radius0 - radius1| >= length, unless both are equal).
  void validate(const std::string& name) const;
  /// Radius of the canonical (unscaled) solid of revolution at canonical height z (m); 0
  /// outside [-radius0, length + radius1].
  double radius_at(double z) const;
  /// Lowest and highest canonical height of the solid: -radius0 and length + radius1.
  double z_min() const { return -radius0; }
  double z_max() const { return length + radius1; }
};

/// Triangulates a capsule's surface with edges of about `edge_length` (m, > 0): rings at
/// uniform arc length along the profile, each ring with about perimeter / edge_length vertices
/// at uniform arc length, neighbouring rings stitched with the shorter diagonals, one vertex
/// per pole. Every vertex lies on the exact surface. Returns a closed, manifold mesh oriented
/// counter-clockwise seen from outside, in the link frame. Throws Error naming `name` on an
/// invalid shape or edge length.
TriMesh tessellate_capsule(const CapsuleShape& shape, double edge_length, const std::string& name);

/// Volume, mass, centre of mass and inertia tensor of the solid bounded by a closed,
/// outward-oriented triangle mesh of uniform density.
struct MassProperties {
  double volume = 0;            ///< m^3
  double mass = 0;              ///< kg
  Vec3 com = Vec3::Zero();      ///< m, in the mesh's frame
  Mat3 inertia = Mat3::Zero();  ///< kg m^2, about the centre of mass, axes of the mesh's frame
};

/// Mass properties of `mesh` (closed, outward-oriented) with `density` (kg/m^3, > 0), by the
/// divergence theorem over signed tetrahedra. Throws Error naming `name` when the density is
/// not finite and > 0 or the enclosed volume is not positive (open or inward-oriented mesh).
MassProperties mass_properties(const TriMesh& mesh, double density, const std::string& name);

/// Triangulates the band between consecutive rows of points (a tube or a sheet built row by
/// row): row r is `rows[r]`, ordered along the row; `closed_rows`: each row is a closed loop
/// (a tube) rather than an open polyline (a sheet). Rows may have different point counts.
/// Between two rows the triangles zip along both, taking at each step the shorter diagonal, so
/// evenly spaced, staggered rows give near-equilateral triangles. Vertices are numbered row by
/// row in the given order. Winding: with rows running counter-clockwise about an axis and each
/// row above the previous one, normals point away from the axis; flip the faces for the other
/// side. Throws Error naming `name` when there are fewer than two rows, or a row has fewer than
/// 2 points (3 for closed rows).
TriMesh stitch_rows(const std::vector<std::vector<Vec3>>& rows, bool closed_rows,
                    const std::string& name);

/// Arc-length parametrisation of an arc of the ellipse (a cos t, b sin t), t in [t0, t1]
/// (radians, t1 > t0; t1 - t0 = 2 pi is the whole ellipse), for placing points at even spacing.
class EllipseArc {
 public:
  /// Semi-axes a, b (m, > 0). Throws Error on invalid arguments.
  EllipseArc(double a, double b, double t0, double t1);
  /// Arc length (m).
  double length() const { return length_; }
  /// Parameter t of the point at arc length s (m) from the start, s clamped to [0, length()].
  double parameter_at(double s) const;
  /// The point (a cos t, b sin t) at arc length s.
  Eigen::Vector2d point_at(double s) const;

 private:
  double a_, b_;
  std::vector<double> t_, s_;  // dense table of parameter and arc length
  double length_ = 0;
};

}  // namespace hood_cloth::assets
