// Helpers of the body tests: temporary folders, hand-written OBJ files, mesh checks.
#pragma once

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>

#include "../common/temp_dir.h"
#include "hood_cloth/core/types.h"

namespace hood_cloth::test {

using hood_cloth::testing::TempDir;

/// Sets an environment variable for the lifetime of the object, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(std::string name, const std::string& value) : name_(std::move(name)) {
    if (const char* old = std::getenv(name_.c_str()))
      old_ = std::pair<bool, std::string>{true, old};
    setenv(name_.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_.first) {
      setenv(name_.c_str(), old_.second.c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::pair<bool, std::string> old_{false, ""};
};

/// OBJ text of a mesh (1-based indices), written by hand so that the body tests do not depend
/// on the mesh writer.
inline std::string obj_text(const TriMesh& m) {
  std::string s;
  for (int i = 0; i < m.num_vertices(); ++i) {
    s += fmt::format("v {} {} {}\n", m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2));
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    s += fmt::format("f {} {} {}\n", m.faces(f, 0) + 1, m.faces(f, 1) + 1, m.faces(f, 2) + 1);
  }
  return s;
}

/// Signed volume by the divergence theorem: positive for a closed outward-oriented mesh.
inline double signed_volume(const Points& v, const Triangles& f) {
  double vol = 0;
  for (int i = 0; i < f.rows(); ++i) {
    const Vec3 a = v.row(f(i, 0)), b = v.row(f(i, 1)), c = v.row(f(i, 2));
    vol += a.dot(b.cross(c)) / 6.0;
  }
  return vol;
}

/// Closed and consistently oriented: every directed edge appears exactly once and its reverse
/// exactly once (so every undirected edge is shared by exactly two triangles).
inline ::testing::AssertionResult closed_and_oriented(const Triangles& f) {
  std::map<std::pair<int, int>, int> directed;
  for (int i = 0; i < f.rows(); ++i) {
    for (int k = 0; k < 3; ++k) ++directed[{f(i, k), f(i, (k + 1) % 3)}];
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1) {
      return ::testing::AssertionFailure()
             << "edge " << edge.first << "->" << edge.second << " used " << count << " times";
    }
    if (!directed.count({edge.second, edge.first})) {
      return ::testing::AssertionFailure()
             << "edge " << edge.first << "-" << edge.second << " has one triangle only";
    }
  }
  return ::testing::AssertionSuccess();
}

/// Expects two isometries to agree within `tol` (rotation and translation).
inline void expect_pose_near(const Isometry& actual, const Isometry& expected, double tol,
                             const std::string& what) {
  EXPECT_LT((actual.matrix() - expected.matrix()).norm(), tol) << what << "\nactual:\n"
                                                               << actual.matrix() << "\nexpected:\n"
                                                               << expected.matrix();
}

}  // namespace hood_cloth::test
