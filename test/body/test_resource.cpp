// Resolving package://, file:// and plain resource URIs.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "body_test_util.h"
#include "hood_cloth/body/resource.h"

namespace hood_cloth {
namespace {

using test::ScopedEnv;
using test::TempDir;

namespace fs = std::filesystem;

bool same_file(const std::string& a, const std::string& b) { return fs::equivalent(a, b); }

// Expects a ResourceError whose message holds `part`.
template <typename F>
void expect_resource_error(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no ResourceError thrown";
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
        << "'" << part << "' missing from: " << e.what();
  }
}

TEST(Resource, PlainAndFilePaths) {
  TempDir dir;
  const std::string file = dir.write("a/b/mesh.stl", "x");
  ResourceResolver r((dir.path() / "a").string());
  EXPECT_TRUE(same_file(r.resolve("b/mesh.stl"), file));
  EXPECT_TRUE(same_file(r.resolve("./b/../b/mesh.stl"), file));
  EXPECT_TRUE(same_file(r.resolve(file), file));
  EXPECT_TRUE(same_file(r.resolve("file://" + file), file));
  EXPECT_TRUE(same_file(r.resolve("file://b/mesh.stl"), file));  // not standard, but seen
}

TEST(Resource, MissingFilesAndBadUris) {
  TempDir dir;
  dir.write("folder/file.txt", "x");
  ResourceResolver r(dir.path().string());
  expect_resource_error([&] { r.resolve("gone.stl"); }, "does not exist");
  expect_resource_error([&] { r.resolve("folder"); }, "not a regular file");
  expect_resource_error([&] { r.resolve("file://"); }, "empty");
  expect_resource_error([&] { r.resolve(""); }, "empty");
  expect_resource_error([&] { r.resolve("ftp://host/a.stl"); }, "unsupported URI scheme 'ftp'");
  expect_resource_error([&] { r.resolve("package://just_a_name"); }, "package://NAME/");
  expect_resource_error([&] { r.resolve("package:///a.stl"); }, "package://NAME/");
}

TEST(Resource, GivenPackagePathsComeFirst) {
  TempDir dir;
  const std::string given = dir.write("given/meshes/m.stl", "x");
  dir.write("searched/pkg/package.xml", "<package/>");
  dir.write("searched/pkg/meshes/m.stl", "x");
  const ScopedEnv search("ROS_PACKAGE_PATH", (dir.path() / "searched").string());
  ResourceResolver r("", {{"pkg", (dir.path() / "given").string()}});
  EXPECT_TRUE(same_file(r.resolve("package://pkg/meshes/m.stl"), given));
  EXPECT_TRUE(same_file(r.package_dir("pkg"), (dir.path() / "given").string()));
}

TEST(Resource, RosPackagePathEntriesInOrder) {
  TempDir dir;
  dir.write("first/pkg/package.xml", "<package/>");
  dir.write("second/pkg/package.xml", "<package/>");
  dir.write("itself/package.xml", "<package/>");
  const ScopedEnv search("ROS_PACKAGE_PATH", (dir.path() / "missing").string() +
                                                 "::" + (dir.path() / "first").string() + ":" +
                                                 (dir.path() / "second").string() + ":" +
                                                 (dir.path() / "itself").string() + "/");
  ResourceResolver r("");
  EXPECT_TRUE(same_file(r.package_dir("pkg"), (dir.path() / "first/pkg").string()));
  // An entry that is a package itself (given with a trailing slash).
  EXPECT_TRUE(same_file(r.package_dir("itself"), (dir.path() / "itself").string()));
}

TEST(Resource, CrawlFollowsRospackRules) {
  TempDir dir;
  dir.write("ws/src/group/deep/pkg/package.xml", "<package/>");
  dir.write("ws/src/outer/package.xml", "<package/>");
  dir.write("ws/src/outer/inner/package.xml", "<package/>");  // inside a package
  dir.write("ws/src/ignored/CATKIN_IGNORE", "");
  dir.write("ws/src/ignored/skipped/package.xml", "<package/>");  // under CATKIN_IGNORE
  dir.write("ws/src/.hidden/secret/package.xml", "<package/>");   // hidden folder
  dir.write("ws/src/group/not_a_pkg/readme.txt", "x");            // no package.xml
  const ScopedEnv search("ROS_PACKAGE_PATH", (dir.path() / "ws/src").string());
  ResourceResolver r("");
  EXPECT_TRUE(same_file(r.package_dir("pkg"), (dir.path() / "ws/src/group/deep/pkg").string()));
  EXPECT_TRUE(same_file(r.package_dir("outer"), (dir.path() / "ws/src/outer").string()));
  for (const char* name : {"inner", "skipped", "secret", "not_a_pkg"}) {
    expect_resource_error([&] { r.package_dir(name); },
                          std::string("package '") + name + "' not found");
  }
}

TEST(Resource, UnknownPackageNamesTheSearchPath) {
  TempDir dir;
  const ScopedEnv search("ROS_PACKAGE_PATH", dir.path().string());
  ResourceResolver r("");
  expect_resource_error([&] { r.resolve("package://ghost/m.stl"); }, "package 'ghost' not found");
  expect_resource_error([&] { r.resolve("package://ghost/m.stl"); }, dir.path().string());
}

}  // namespace
}  // namespace hood_cloth
