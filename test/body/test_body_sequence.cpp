// Body mesh sequences from files, their sampling, and body velocities.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../common/small_meshes.h"
#include "body_test_util.h"
#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

using test::TempDir;
using testing::tetrahedron;

// Frame k: the tetrahedron moved by k * (0.1, 0, -0.2) and its apex raised by 0.05 k.
TriMesh frame(int k) {
  TriMesh m = tetrahedron();
  m.vertices.rowwise() += k * Eigen::RowVector3d(0.1, 0, -0.2);
  m.vertices(3, 2) += 0.05 * k;
  return m;
}

void write_frames(const TempDir& dir, int first, int count) {
  for (int k = first; k < first + count; ++k) {
    dir.write(fmt::format("body_{:03d}.obj", k), test::obj_text(frame(k - first)));
  }
}

std::string pattern(const TempDir& dir) { return (dir.path() / "body_%03d.obj").string(); }

// Expects an Error whose message holds `part`.
template <typename F>
void expect_error(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
        << "'" << part << "' missing from: " << e.what();
  }
}

TEST(BodyMeshSequence, LoadsFramesUntilOneIsMissingAndInterpolates) {
  TempDir dir;
  write_frames(dir, 0, 3);
  dir.write("body_004.obj", test::obj_text(frame(4)));  // after the gap: not part of it
  const BodyMeshSequence seq = BodyMeshSequence::from_files(pattern(dir), 10.0);
  ASSERT_EQ(seq.frames.size(), 3u);
  ASSERT_EQ(seq.times.size(), 3u);
  EXPECT_DOUBLE_EQ(seq.times[0], 0.0);
  EXPECT_DOUBLE_EQ(seq.times[2], 0.2);
  EXPECT_EQ(seq.faces.rows(), 4);
  EXPECT_EQ(seq.frames[0].rows(), 4);
  // Vertex correspondence between frames: each moved by the frame offset.
  const Points shift = seq.frames[1] - seq.frames[0];
  EXPECT_TRUE(shift.col(0).isConstant(0.1, 1e-6));

  Points out;
  seq.sample(0.15, out);  // halfway between frames 1 and 2
  EXPECT_TRUE(out.isApprox(0.5 * (seq.frames[1] + seq.frames[2]), 1e-12));
  const double* data = out.data();
  seq.sample(-1.0, out);
  EXPECT_EQ(out, seq.frames[0]);
  seq.sample(5.0, out);
  EXPECT_EQ(out, seq.frames[2]);
  EXPECT_EQ(out.data(), data) << "sample() reallocated a buffer of the right size";
  seq.sample(0.1, out);
  EXPECT_TRUE(out.isApprox(seq.frames[1], 1e-12));
  EXPECT_THROW(seq.sample(NAN, out), Error);
}

TEST(BodyMeshSequence, StartsAtOneWhenThereIsNoFrameZero) {
  TempDir dir;
  write_frames(dir, 1, 2);
  const BodyMeshSequence seq = BodyMeshSequence::from_files(pattern(dir), 30.0);
  EXPECT_EQ(seq.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(seq.times[1], 1.0 / 30.0);
}

TEST(BodyMeshSequence, TopologyMismatchNamesTheFile) {
  TempDir dir;
  write_frames(dir, 0, 2);
  TriMesh other = frame(2);
  other.faces << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;  // same sizes, flipped triangles
  dir.write("body_002.obj", test::obj_text(other));
  expect_error([&] { BodyMeshSequence::from_files(pattern(dir), 10.0); }, "body_002.obj");
  expect_error([&] { BodyMeshSequence::from_files(pattern(dir), 10.0); }, "topology differs");

  TempDir dir2;
  write_frames(dir2, 0, 1);
  dir2.write("body_001.obj", test::obj_text(make_box(Vec3(1, 1, 1))));
  expect_error([&] { BodyMeshSequence::from_files(pattern(dir2), 10.0); }, "8 vertices");
}

TEST(BodyMeshSequence, BadPatternsAndRates) {
  TempDir dir;
  write_frames(dir, 0, 2);
  expect_error([&] { BodyMeshSequence::from_files((dir.path() / "body.obj").string(), 10); },
               "integer conversion");
  expect_error([&] { BodyMeshSequence::from_files((dir.path() / "%s.obj").string(), 10); },
               "integer conversion");
  expect_error([&] { BodyMeshSequence::from_files((dir.path() / "%d_%d.obj").string(), 10); },
               "integer conversion");
  expect_error([&] { BodyMeshSequence::from_files((dir.path() / "none_%d.obj").string(), 10); },
               "no file for frame 0");
  expect_error([&] { BodyMeshSequence::from_files(pattern(dir), 0.0); }, "fps");
  // A literal percent sign is fine.
  dir.write("100%_0.obj", test::obj_text(frame(0)));
  EXPECT_EQ(BodyMeshSequence::from_files((dir.path() / "100%%_%d.obj").string(), 10).frames.size(),
            1u);
}

TEST(BodyMeshSequence, UnreadableFrameIsAMeshError) {
  TempDir dir;
  write_frames(dir, 0, 1);
  dir.write("body_001.obj", "garbage\n");
  EXPECT_THROW(BodyMeshSequence::from_files(pattern(dir), 10.0), MeshError);
}

TEST(BodyMeshSequence, EmptyOrInconsistentSequenceCannotBeSampled) {
  BodyMeshSequence seq;
  Points out;
  EXPECT_THROW(seq.sample(0, out), Error);
  seq.frames.push_back(Points::Zero(2, 3));
  EXPECT_THROW(seq.sample(0, out), Error);  // no time for the frame
  seq.times.push_back(0.0);
  seq.sample(3.0, out);
  EXPECT_EQ(out.rows(), 2);
}

TEST(BodyVelocity, FiniteDifferenceOfPoses) {
  Points x0(2, 3), x1(2, 3);
  x0 << 0, 0, 0, 1, 1, 1;
  x1 << 0.1, 0, -0.2, 1, 1, 1;
  const Points v = body_velocity(x0, x1, 0.05);
  Points expected(2, 3);
  expected << 2, 0, -4, 0, 0, 0;
  EXPECT_TRUE(v.isApprox(expected, 1e-12));
  EXPECT_THROW(body_velocity(x0, Points::Zero(3, 3), 0.05), Error);
  EXPECT_THROW(body_velocity(x0, x1, 0.0), Error);
  EXPECT_THROW(body_velocity(x0, x1, NAN), Error);
}

}  // namespace
}  // namespace hood_cloth
