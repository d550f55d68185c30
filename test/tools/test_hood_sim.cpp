// The offline command, as a user runs it: the real hood_sim executable on a small scene whose
// frames bag the test writes. One garment message per input frame with the input stamps; a run
// that is stopped (SIGTERM) or killed (SIGKILL) mid-way leaves the earlier output untouched.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../common/grid_mesh.h"
#include "../common/process.h"
#include "../common/temp_dir.h"
#include "hood_cloth/body/motion.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/ros/bag_io.h"

namespace hood_cloth {
namespace {

namespace fs = std::filesystem;
using testing::slurp;
using testing::wait_exit;

const std::string kHoodSim = std::string(HOOD_BINARY_DIR) + "/lib/hood_cloth/hood_sim";
constexpr double kStartStamp = 1000.0;  // s, the first input frame's stamp

// A 6 x 6 cloth (36 vertices, 4 cm spacing) held at its top corners by the frame `hand`, which
// sways along x; no body. `frames` input frames at 30 Hz.
struct SmallScene {
  testing::TempDir dir;
  std::string scene;
  explicit SmallScene(int frames) {
    TriMesh cloth = testing::grid_mesh(6, 6, 0.04);
    save_mesh(cloth, dir.file("cloth.obj"));
    write_motion("sway.bag", frames);
    scene = dir.write("scene.yaml",
                      "name: small\n"
                      "frames:\n  - {name: hand}\n"
                      "frames_motion: sway.bag\n"
                      "garments:\n"
                      "  - name: cloth\n    mesh: cloth.obj\n"
                      "    pins: [{name: top, frame: hand, vertices: [0, 5]}]\n"
                      "solver: {type: newton}\n");
  }
  // Writes a bag of `frames` poses of `hand` (30 Hz) to `name`; returns its path.
  std::string write_motion(const std::string& name, int frames) const {
    FrameMotion m;
    m.name = name;
    m.start_stamp = kStartStamp;
    m.frame_names = {"hand"};
    m.poses.resize(1);
    for (int i = 0; i < frames; ++i) {
      m.times.push_back(i / 30.0);
      Isometry pose = Isometry::Identity();
      pose.translation() = Vec3(0.05 * std::sin(i / 10.0), 0.0, 0.0);
      m.poses[0].push_back(pose);
    }
    const std::string path = dir.file(name);
    write_frame_motion_bag(path, m, "world");
    return path;
  }
  // Runs hood_sim to completion with `extra` arguments; returns its exit status.
  int run(const std::vector<std::string>& extra) const {
    std::vector<std::string> args{scene, "--no-progress"};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string log = dir.file("run.log");
    const int rc = wait_exit(testing::spawn(kHoodSim, args, log));
    EXPECT_EQ(rc, 0) << slurp(log);
    return rc;
  }
};

TEST(HoodSim, WritesOneGarmentMessagePerInputFrameWithTheInputStamps) {
  SmallScene s(45);
  const std::string out = s.dir.file("out.bag"), summary = s.dir.file("out.json");
  ASSERT_EQ(s.run({"-o", out, "-s", summary}), 0);
  const std::vector<GarmentBagFrame> frames = read_garment_bag(out);
  ASSERT_EQ(frames.size(), 45u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_NEAR(frames[i].stamp, kStartStamp + static_cast<double>(i) / 30.0, 1e-6) << i;
    EXPECT_EQ(frames[i].garment, "cloth");
    ASSERT_EQ(frames[i].vertices.rows(), 36);
    EXPECT_TRUE(frames[i].vertices.allFinite()) << i;
  }
  EXPECT_NE(slurp(summary).find("\"input_frames\": 45"), std::string::npos) << slurp(summary);
  EXPECT_FALSE(fs::exists(out + ".partial"));
  // --steps-csv: a header and one row per step of the garment, renamed into place when complete.
  const std::string steps = s.dir.file("steps.csv");
  ASSERT_EQ(s.run({"-o", out, "--steps-csv", steps}), 0);
  EXPECT_FALSE(fs::exists(steps + ".partial"));
  std::istringstream csv(slurp(steps));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("step,time_s,garment,newton_iterations,converged,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(line.rfind(std::to_string(rows) + ",", 0), 0u) << line;
    EXPECT_NE(line.find(",cloth,"), std::string::npos) << line;
  }
  EXPECT_NE(slurp(summary).find(fmt::format("\"steps\": {}", rows)), std::string::npos)
      << rows << " rows\n"
      << slurp(summary);
  // --max-frames cuts the run, still one message per frame answered.
  ASSERT_EQ(s.run({"-o", out, "-n", "7"}), 0);
  EXPECT_EQ(read_garment_bag(out).size(), 7u);
}

// A 6 x 6 cloth (4 cm spacing) at z = 0 over a 40 cm plate whose top face is at z = -1 cm and
// rises by `rise_per_frame` m a frame for 10 frames (joint `lift` of plate.urdf), then stays; 30
// frames at 30 Hz. Returns the scene file's path in `dir`, solved by `solver` (a YAML map).
std::string write_plate_scene(const testing::TempDir& dir, double rise_per_frame,
                              const std::string& solver) {
  dir.write("plate.urdf",
            "<robot name=\"plate\">\n"
            "  <link name=\"base\"><collision><origin xyz=\"0 0 -1\"/>"
            "<geometry><box size=\"0.1 0.1 0.1\"/></geometry></collision></link>\n"
            "  <link name=\"plate\"><collision><origin xyz=\"0.1 0.1 -0.02\"/>"
            "<geometry><box size=\"0.4 0.4 0.02\"/></geometry></collision></link>\n"
            "  <joint name=\"lift\" type=\"prismatic\"><parent link=\"base\"/>"
            "<child link=\"plate\"/><axis xyz=\"0 0 1\"/>"
            "<limit lower=\"0\" upper=\"0.1\" effort=\"1\" velocity=\"1\"/></joint>\n"
            "</robot>\n");
  JointMotion motion;
  motion.name = "lift";
  motion.start_stamp = kStartStamp;
  motion.joint_names = {"lift"};
  for (int i = 0; i < 30; ++i) {
    motion.times.push_back(i / 30.0);
    motion.positions.push_back(Eigen::VectorXd::Constant(1, std::min(i, 10) * rise_per_frame));
    motion.root_poses.push_back(Isometry::Identity());
  }
  write_joint_motion_bag(dir.file("lift.bag"), motion, "/joint_states", "world", "base");
  save_mesh(testing::grid_mesh(6, 6, 0.04), dir.file("cloth.obj"));
  return dir.write("scene.yaml",
                   "name: plate\n"
                   "body: {type: urdf, urdf: plate.urdf, motion: lift.bag, root_frame: base}\n"
                   "garments:\n  - {name: cloth, mesh: cloth.obj}\n"
                   "solver: " +
                       solver + "\n");
}

// --steps-csv on a URDF body: the cloth, dropped 1 cm onto a plate that rises 1 cm, lies on it:
// its most stretched edge is reported next to the link `plate`, within a few mm outside it.
TEST(HoodSim, StepsCsvNamesTheBodyLinkUnderTheCloth) {
  const testing::TempDir dir;
  const std::string scene = write_plate_scene(dir, 0.001, "{type: newton}");
  const std::string steps = dir.file("steps.csv"), log = dir.file("run.log");
  ASSERT_EQ(wait_exit(testing::spawn(
                kHoodSim, {scene, "--no-progress", "-o", dir.file("out.bag"), "--steps-csv", steps},
                log)),
            0)
      << slurp(log);
  std::istringstream csv(slurp(steps));
  std::string line;
  std::getline(csv, line);
  const auto column = [&](const std::string& name) {
    std::istringstream header(line);
    std::string cell;
    for (int k = 0; std::getline(header, cell, ','); ++k)
      if (cell == name) return k;
    return -1;
  };
  const int stretch_link = column("stretch_link"), distance = column("stretch_link_distance_mm");
  const int compressed = column("compression_v0"), compression_link = column("compression_link");
  const int inside = column("inside_vertices");
  ASSERT_GE(inside, 0) << line;
  ASSERT_GE(column("deepest_link"), 0) << line;
  ASSERT_GE(stretch_link, 0) << line;
  ASSERT_GE(distance, 0) << line;
  ASSERT_GE(compressed, 0) << line;
  ASSERT_GE(compression_link, 0) << line;
  const size_t columns = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  int rows = 0, compressed_rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    cells.resize(columns);      // trailing empty cells
    if (++rows < 20) continue;  // settled on the plate from here on
    EXPECT_EQ(cells[static_cast<size_t>(stretch_link)], "plate") << line;
    const double mm = std::stod(cells[static_cast<size_t>(distance)]);
    EXPECT_GT(mm, -2.0) << line;
    EXPECT_LT(mm, 10.0) << line;
    EXPECT_EQ(cells[static_cast<size_t>(inside)], "0") << line;  // on the plate, not in it
    if (cells[static_cast<size_t>(compressed)] != "-1") {
      ++compressed_rows;
      EXPECT_EQ(cells[static_cast<size_t>(compression_link)], "plate") << line;
    }
  }
  EXPECT_EQ(rows, 29);
  EXPECT_GT(compressed_rows, 0);
}

// The network solver with its step corrections (solver.strain_limit, solver.lift_out_of_body), on
// the shipped model: the plate rises 5 mm a frame under the cloth. The summary and the printed
// solver line say that they ran and how often they acted, and the published steps keep within
// them: the limit alone bounds the stretch; with the lift, which has the last word, nothing is
// inside the plate.
TEST(HoodSim, NetworkSummaryCountsTheCorrectedSteps) {
  const auto run = [](const std::string& corrections, std::string* printed, std::string* steps) {
    const testing::TempDir dir;
    const std::string scene = write_plate_scene(dir, 0.005,
                                                "{type: network, weights: " HOOD_SOURCE_DIR
                                                "/models/default/model.safetensors, threads: 1, " +
                                                    corrections + "}");
    const std::string summary = dir.file("out.json"), log = dir.file("run.log");
    const std::string csv = dir.file("steps.csv");
    const int rc = wait_exit(testing::spawn(
        kHoodSim,
        {scene, "--no-progress", "-o", dir.file("out.bag"), "-s", summary, "--steps-csv", csv},
        log));
    *printed = slurp(log);
    *steps = slurp(csv);
    EXPECT_EQ(rc, 0) << *printed;
    return nlohmann::json::parse(slurp(summary));
  };
  std::string printed, steps;
  const nlohmann::json limited =
      run("strain_limit: 0.02, strain_limit_iterations: 200", &printed, &steps);
  EXPECT_NE(printed.find("edges stretched past 2% shortened to it"), std::string::npos) << printed;
  EXPECT_EQ(printed.find("lifted out"), std::string::npos) << printed;
  EXPECT_EQ(limited.at("strain_limit"), 0.02);
  EXPECT_EQ(limited.at("lift_out_of_body"), false);
  const nlohmann::json& cloth = limited.at("garments").at("cloth");
  EXPECT_EQ(cloth.at("steps"), 29);
  EXPECT_EQ(cloth.at("nan_steps"), 0);
  EXPECT_GT(cloth.at("strain_limit_steps").get<int>(), 0) << cloth.dump(2);
  EXPECT_GT(cloth.at("max_stretch_before_limit").get<double>(), 0.05) << cloth.dump(2);
  EXPECT_LT(cloth.at("max_edge_stretch").get<double>(), 0.021) << cloth.dump(2);
  EXPECT_EQ(cloth.at("free_lift_steps"), 0) << cloth.dump(2);
  // The steps CSV: each step's count of shortened edges and its stretch before the limit.
  std::istringstream csv(steps);
  std::string header, line;
  std::getline(csv, header);
  EXPECT_NE(header.find(",strain_limited_edges,stretch_before_limit"), std::string::npos) << header;
  int limited_rows = 0;
  while (std::getline(csv, line)) {
    const auto last = line.rfind(','), before = line.rfind(',', last - 1);
    const int edges = std::stoi(line.substr(before + 1, last - before - 1));
    const double stretch_before = std::stod(line.substr(last + 1));
    if (edges > 0) {
      ++limited_rows;
      EXPECT_GT(stretch_before, 0.02) << line;
    }
  }
  EXPECT_EQ(limited_rows, cloth.at("strain_limit_steps").get<int>());

  const nlohmann::json both = run(
      "strain_limit: 0.02, strain_limit_iterations: 200, lift_out_of_body: true", &printed, &steps);
  EXPECT_NE(printed.find("free vertices inside the body lifted out"), std::string::npos) << printed;
  EXPECT_EQ(both.at("lift_out_of_body"), true);
  const nlohmann::json& lifted = both.at("garments").at("cloth");
  EXPECT_EQ(lifted.at("nan_steps"), 0);
  EXPECT_GT(lifted.at("strain_limit_steps").get<int>(), 0) << lifted.dump(2);
  EXPECT_GT(lifted.at("free_lift_steps").get<int>(), 0) << lifted.dump(2);
  EXPECT_EQ(lifted.at("max_free_penetration_m"), 0.0) << lifted.dump(2);
}

// Starts a long run over `out`, waits until its partial bag holds at least one flushed chunk
// (rosbag writes in chunks of 768 KB, ~230 frames of this scene), then sends `signal_number`.
// Returns the run's exit status.
int interrupt_long_run(const SmallScene& s, const std::string& out, int signal_number) {
  const std::string long_motion = s.write_motion("long.bag", 20000);
  const std::string log = s.dir.file("long.log");
  const pid_t pid = testing::spawn(kHoodSim,
                                   {s.scene, "--no-progress", "--frames-motion", long_motion, "-o",
                                    out, "-s", s.dir.file("out.json")},
                                   log);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::error_code ec;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto size = fs::file_size(out + ".partial", ec);
    if (!ec && size > 800 * 1024) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GT(fs::file_size(out + ".partial", ec), 800u * 1024u) << "the run never got going\n"
                                                               << slurp(log);
  kill(pid, signal_number);
  return wait_exit(pid);
}

TEST(HoodSim, StoppedMidRunLeavesTheEarlierOutputAndRemovesThePartialBag) {
  SmallScene s(30);
  const std::string out = s.dir.file("out.bag"), summary = s.dir.file("out.json");
  ASSERT_EQ(s.run({"-o", out, "-s", summary}), 0);
  const std::string earlier_bag = slurp(out), earlier_summary = slurp(summary);
  ASSERT_FALSE(earlier_bag.empty());

  EXPECT_EQ(interrupt_long_run(s, out, SIGTERM), 130) << slurp(s.dir.file("long.log"));
  EXPECT_NE(slurp(s.dir.file("long.log")).find("stopped after"), std::string::npos);
  EXPECT_EQ(slurp(out), earlier_bag);
  EXPECT_EQ(slurp(summary), earlier_summary);
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_EQ(read_garment_bag(out).size(), 30u);
}

TEST(HoodSim, KilledMidRunLeavesTheEarlierOutputIntactAndTheNextRunCompletes) {
  SmallScene s(30);
  const std::string out = s.dir.file("out.bag"), summary = s.dir.file("out.json");
  ASSERT_EQ(s.run({"-o", out, "-s", summary}), 0);
  const std::string earlier_bag = slurp(out), earlier_summary = slurp(summary);

  EXPECT_EQ(interrupt_long_run(s, out, SIGKILL), 128 + SIGKILL);
  EXPECT_EQ(slurp(out), earlier_bag);
  EXPECT_EQ(slurp(summary), earlier_summary);
  EXPECT_EQ(read_garment_bag(out).size(), 30u);

  // The killed run's .partial is left behind; the next run writes over it and completes.
  ASSERT_EQ(s.run({"-o", out, "-s", summary, "-n", "12"}), 0);
  EXPECT_EQ(read_garment_bag(out).size(), 12u);
  EXPECT_FALSE(fs::exists(out + ".partial"));
}

}  // namespace
}  // namespace hood_cloth
