#include <gtest/gtest.h>

#include <fstream>

#include "../common/temp_dir.h"
#include "hood_cloth/viz/render.h"

namespace hood_cloth {
namespace {

TEST(Render, DrawsAMeshInFrontOfTheCameraAndNothingBehindIt) {
  Points v(4, 3);
  v << -0.5, 0, 0.4, 0.5, 0, 0.4, 0.5, 0, 1.4, -0.5, 0, 1.4;  // a square in the x-z plane
  Triangles f(2, 3);
  f << 0, 1, 2, 0, 2, 3;
  Camera cam;
  cam.eye = Vec3(0, -3, 0.9);
  cam.target = Vec3(0, 0, 0.9);
  cam.width = 64;
  cam.height = 64;
  const Image image = render({{&v, &f, Eigen::Vector3f(1, 0, 0)}}, cam);
  ASSERT_EQ(image.rgb.size(), 64u * 64u * 3u);
  const auto pixel = [&](int x, int y) { return &image.rgb[(y * 64 + x) * 3]; };
  EXPECT_GT(pixel(32, 32)[0], 150);  // red square at the centre
  EXPECT_LT(pixel(32, 32)[1], 30);
  EXPECT_GT(pixel(1, 1)[1], 200);  // background in the corner

  cam.eye = Vec3(0, 3, 0.9);  // from the other side: the square is still lit (two-sided)
  EXPECT_GT(render({{&v, &f, Eigen::Vector3f(1, 0, 0)}}, cam).rgb[(32 * 64 + 32) * 3], 150);
  cam.target = Vec3(0, 6, 0.9);  // looking away: nothing drawn
  EXPECT_GT(render({{&v, &f, Eigen::Vector3f(1, 0, 0)}}, cam).rgb[(32 * 64 + 32) * 3 + 1], 200);
}

TEST(Render, NearerTriangleWins) {
  Points v(6, 3);
  v << -1, 0, -1, 1, 0, -1, 0, 0, 1,    // far, red
      -1, -1, -1, 1, -1, -1, 0, -1, 1;  // near, blue
  Triangles f(2, 3);
  f << 0, 1, 2, 3, 4, 5;
  Camera cam;
  cam.eye = Vec3(0, -4, 0);
  cam.target = Vec3(0, 0, 0);
  cam.width = cam.height = 32;
  const Points far = v.topRows(3), near = v.bottomRows(3);
  Triangles one(1, 3);
  one << 0, 1, 2;
  // Near drawn first, far second: the z-buffer must keep the near one.
  const Image image = render(
      {{&near, &one, Eigen::Vector3f(0, 0, 1)}, {&far, &one, Eigen::Vector3f(1, 0, 0)}}, cam);
  const auto* p = &image.rgb[(16 * 32 + 16) * 3];
  EXPECT_GT(p[2], 150);
  EXPECT_LT(p[0], 30);
}

TEST(Render, WritesAPngAndRejectsBadInput) {
  testing::TempDir dir;
  Image image;
  image.width = 3;
  image.height = 2;
  image.rgb.assign(18, 128);
  const auto path = dir.file("a.png");
  write_png(image, path);
  std::ifstream in(path, std::ios::binary);
  char magic[8];
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_THROW(write_png(image, dir.file("missing/dir/a.png")), Error);
  Camera bad;
  bad.width = 0;
  EXPECT_THROW(render({}, bad), Error);
  Points v(1, 3);
  v.setZero();
  Triangles f(1, 3);
  f << 0, 1, 2;
  EXPECT_THROW(render({{&v, &f, Eigen::Vector3f::Ones()}}, Camera()), Error);
  EXPECT_EQ(concat_horizontal({image, image}).width, 6);
}

}  // namespace
}  // namespace hood_cloth
