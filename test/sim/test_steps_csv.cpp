// The per-step CSV (StepsCsv) of hood_sim and hood_stress: a row per garment per step whose
// worst edges are the ones edge_strain() finds in the state, written under its name only once
// finished.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../common/grid_mesh.h"
#include "../common/temp_dir.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/sim/steps_csv.h"

namespace hood_cloth {
namespace {

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> cells;
  std::istringstream row(line);
  for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();  // a trailing empty cell
  return cells;
}

// A 7 x 7 cloth (2 cm spacing) hanging from its two top corners, no body: as it falls into a U
// the top edge stretches and the cloth below narrows, so both a stretched and a compressed edge.
SceneModel hanging_cloth(const testing::TempDir& dir) {
  TriMesh cloth = testing::grid_mesh(7, 7, 0.02);
  for (int v = 0; v < cloth.num_vertices(); ++v) {
    cloth.vertices(v, 2) = -cloth.vertices(v, 1);
    cloth.vertices(v, 1) = 0.0;
  }
  save_mesh(cloth, dir.file("cloth.obj"));
  const std::string scene = dir.write("scene.yaml",
                                      "frames:\n  - {name: hand}\n"
                                      "garments:\n"
                                      "  - name: cloth\n    mesh: cloth.obj\n"
                                      "    pins: [{name: top, frame: hand, vertices: [0, 6]}]\n"
                                      "solver: {type: newton}\n");
  return SceneModel::build(SceneConfig::load(scene));
}

TEST(StepsCsv, RowsNameTheWorstEdgesOfEachStep) {
  const testing::TempDir dir;
  const SceneModel model = hanging_cloth(dir);
  const std::string path = dir.file("out/steps.csv");
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  std::vector<EdgeStrain> expected;
  {
    StepsCsv csv(model, path);
    EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
    for (int k = 1; k <= 8; ++k) {
      BodyFrame f = rest_frame(model);
      f.time = k * model.config.dt;
      sim.step(state, f);
      csv.write(sim, state);
      expected.push_back(edge_strain(model.garments[0].cloth, state.x_curr[0]));
    }
    EXPECT_FALSE(std::filesystem::exists(path));  // not under its name before finish()
    csv.finish();
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));

  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = cells_of(line);
  const auto column = [&](const std::string& name) {
    for (size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    ADD_FAILURE() << "no column " << name << " in " << line;
    return size_t{0};
  };
  const auto& edges = model.garments[0].cloth.topology.edges;
  int rows = 0, compressed_rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = cells_of(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    const EdgeStrain& e = expected[static_cast<size_t>(rows)];
    ++rows;
    EXPECT_EQ(cells[column("step")], std::to_string(rows)) << line;
    EXPECT_EQ(cells[column("garment")], "cloth") << line;
    EXPECT_NEAR(std::stod(cells[column("max_stretch")]), e.stretch, 1e-5) << line;
    EXPECT_NEAR(std::stod(cells[column("max_compression")]), e.compression, 1e-5) << line;
    ASSERT_GE(e.stretch_edge, 0) << line;
    EXPECT_EQ(std::stoi(cells[column("stretch_v0")]),
              edges[static_cast<size_t>(e.stretch_edge)].v0);
    EXPECT_EQ(std::stoi(cells[column("stretch_v1")]),
              edges[static_cast<size_t>(e.stretch_edge)].v1);
    if (e.compression_edge >= 0) {
      ++compressed_rows;
      const auto& c = edges[static_cast<size_t>(e.compression_edge)];
      EXPECT_EQ(std::stoi(cells[column("compression_v0")]), c.v0) << line;
      EXPECT_EQ(std::stoi(cells[column("compression_v1")]), c.v1) << line;
    } else {
      EXPECT_EQ(cells[column("compression_v0")], "-1") << line;
    }
    // No body: no link is named, no vertex counted inside.
    EXPECT_EQ(cells[column("compression_link")], "") << line;
    EXPECT_EQ(cells[column("stretch_link")], "") << line;
    EXPECT_EQ(cells[column("inside_vertices")], "-1") << line;
    // Newton lifts no free vertex (solver.lift_out_of_body is the network's).
    EXPECT_EQ(cells[column("free_lifted")], "0") << line;
    EXPECT_EQ(cells[column("max_free_lift_mm")], "0.000") << line;
    EXPECT_EQ(cells[column("strain_limited_edges")], "0") << line;  // nor limits a stretch
    EXPECT_EQ(cells[column("stretch_before_limit")], "0.00000") << line;
  }
  EXPECT_EQ(rows, 8);
  EXPECT_GT(compressed_rows, 0);
}

TEST(StepsCsv, AnUnfinishedFileIsRemoved) {
  const testing::TempDir dir;
  const SceneModel model = hanging_cloth(dir);
  const std::string path = dir.file("steps.csv");
  { StepsCsv csv(model, path); }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  // A folder that cannot be written is named.
  dir.write("file", "");
  try {
    StepsCsv csv(model, dir.file("file/steps.csv"));
    FAIL() << "wrote under a file";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("file/steps.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
