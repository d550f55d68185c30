// The peers (Bullet's soft body, MuJoCo's composite cloth) on small grids built here: they build,
// fall at g, follow their pins, stay on a box, and reject bad input with a clear PeerError.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>

#include "../common/grid_mesh.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/peers/compare.h"
#include "hood_cloth/peers/peer.h"
#include "hood_cloth/sim/scene_config.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth::peers {
namespace {

using Factory = std::function<std::unique_ptr<Peer>(const PeerScene&)>;

struct Named {
  std::string name;
  Factory make;
};

std::vector<Named> all_peers() {
  return {{"bullet", [](const PeerScene& s) { return make_bullet_peer(s); }},
          {"mujoco", [](const PeerScene& s) { return make_mujoco_peer(s); }}};
}

// An 11 x 11 grid of 3 cm spacing (30 cm square) at height z, centred on the origin, no pins,
// one frame (the world, identity) and no body.
PeerScene grid_scene(double z) {
  PeerScene s;
  s.name = "grid";
  s.rest = testing::grid_mesh(11, 11, 0.03, z, -0.15, -0.15);
  s.material.area_density = 0.2;
  s.material.bending = 1e-5;
  s.rest_frames = {Isometry::Identity()};
  return s;
}

double mean_z(const Points& x) { return x.col(2).mean(); }

TEST(Peers, EachBuildsFromASmallGrid) {
  for (const auto& p : all_peers()) {
    SCOPED_TRACE(p.name);
    const PeerScene s = grid_scene(1.0);
    const auto peer = p.make(s);
    EXPECT_EQ(peer->method(), p.name);
    EXPECT_EQ(peer->positions().rows(), s.rest.vertices.rows());
    EXPECT_LT((peer->positions() - s.rest.vertices).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_FALSE(peer->setup().empty());
    const Points& x = peer->step(s.rest_frames);
    EXPECT_TRUE(x.allFinite());
  }
}

TEST(Peers, FreeClothFallsAtG) {
  for (const auto& p : all_peers()) {
    SCOPED_TRACE(p.name);
    const PeerScene s = grid_scene(1.0);
    const auto peer = p.make(s);
    const int frames = 6;
    for (int k = 0; k < frames; ++k) peer->step(s.rest_frames);
    const double t = frames * s.dt;
    const double fall = mean_z(s.rest.vertices) - mean_z(peer->positions());
    EXPECT_NEAR(fall, 0.5 * 9.81 * t * t, 0.05 * 0.5 * 9.81 * t * t);
    // A flat cloth falls flat: no vertex lags or leads by more than a millimetre.
    const Points d = s.rest.vertices - peer->positions();
    EXPECT_LT(d.col(2).maxCoeff() - d.col(2).minCoeff(), 1e-3);
  }
}

TEST(Peers, PinnedVerticesFollowTheirFrame) {
  for (const auto& p : all_peers()) {
    SCOPED_TRACE(p.name);
    PeerScene s = grid_scene(1.0);
    // Two corners of the near edge follow frame 1 (a hand at the grid's centre), the others hang.
    const Isometry hand0 = Isometry(Eigen::Translation3d(0, 0, 1.0));
    s.rest_frames.push_back(hand0);
    PeerPin pin{"edge", 1, {0, 10}, Points(2, 3)};
    for (int i = 0; i < 2; ++i) {
      pin.local.row(i) =
          (hand0.inverse() * Vec3(s.rest.vertices.row(pin.vertices[i]).transpose())).transpose();
    }
    s.pins.push_back(pin);
    const auto peer = p.make(s);
    std::vector<Isometry> frames = s.rest_frames;
    double worst = 0;
    for (int k = 1; k <= 20; ++k) {
      // 10 cm up and 0.3 rad about z over 20 frames.
      frames[1] =
          Eigen::Translation3d(0, 0, 1.0 + 0.005 * k) * Eigen::AngleAxisd(0.015 * k, Vec3::UnitZ());
      const Points& x = peer->step(frames);
      for (int i = 0; i < 2; ++i) {
        const Vec3 target = frames[1] * Vec3(pin.local.row(i).transpose());
        worst = std::max(worst, (Vec3(x.row(pin.vertices[i]).transpose()) - target).norm());
      }
      ASSERT_TRUE(x.allFinite());
    }
    // Bullet moves pinned nodes exactly (float); MuJoCo holds them by soft connect constraints.
    EXPECT_LT(worst, p.name == "bullet" ? 1e-5 : 5e-3);
    // The rest of the cloth hangs below the pins.
    EXPECT_LT(peer->positions().col(2).minCoeff(), 1.0);
  }
}

TEST(Peers, ClothDroppedOnABoxDoesNotPassThrough) {
  for (const auto& p : all_peers()) {
    SCOPED_TRACE(p.name);
    PeerScene s = grid_scene(0.2);
    // A 40 x 40 x 20 cm box, top at z = 0.1, on frame 0 (static).
    PeerBodyPart box;
    box.name = "box";
    box.frame = 0;
    box.mesh = make_box(Vec3(0.4, 0.4, 0.2));
    s.body.push_back(box);
    const auto peer = p.make(s);
    double lowest = 1;
    for (int k = 0; k < 30; ++k) {
      const Points& x = peer->step(s.rest_frames);
      ASSERT_TRUE(x.allFinite());
      lowest = std::min(lowest, x.col(2).minCoeff());
    }
    // It came down onto the box (10 cm of fall) and no vertex went more than 2 mm into it.
    EXPECT_LT(mean_z(peer->positions()), 0.13);
    EXPECT_GT(lowest, 0.1 - 0.002);
  }
}

void expect_error(const Factory& make, const PeerScene& s, const std::string& words) {
  try {
    make(s);
    ADD_FAILURE() << "no error; expected one naming '" << words << "'";
  } catch (const PeerError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("garment 'grid'"), std::string::npos) << e.what();
  }
}

TEST(Peers, BadInputThrowsAClearError) {
  for (const auto& p : all_peers()) {
    SCOPED_TRACE(p.name);
    PeerScene empty = grid_scene(1.0);
    empty.rest = TriMesh();
    expect_error(p.make, empty, "empty rest mesh");

    PeerScene pinned = grid_scene(1.0);
    pinned.pins.push_back({"corner", 0, {1000}, Points::Zero(1, 3)});
    expect_error(p.make, pinned, "pinned vertex 1000 out of range (121 vertices)");

    PeerScene frame = grid_scene(1.0);
    frame.pins.push_back({"corner", 3, {0}, Points::Zero(1, 3)});
    expect_error(p.make, frame, "pin set 'corner': frame index 3 out of range");

    for (const double dt : {0.0, -0.01, std::nan("")}) {
      PeerScene bad_dt = grid_scene(1.0);
      bad_dt.dt = dt;
      expect_error(p.make, bad_dt, "dt must be finite and > 0");
    }
    const PeerScene ok = grid_scene(1.0);
    const auto peer = p.make(ok);
    EXPECT_THROW(peer->step({}), PeerError);
  }
  // MuJoCo's composite cloth is a flat rectangular grid only.
  PeerScene curved = grid_scene(1.0);
  for (int v = 0; v < curved.rest.num_vertices(); ++v) {
    curved.rest.vertices(v, 2) += 0.5 * curved.rest.vertices(v, 0) * curved.rest.vertices(v, 0);
  }
  expect_error([](const PeerScene& s) { return make_mujoco_peer(s); }, curved,
               "not a flat rectangle");
}

TEST(Peers, FlatRectangles) {
  EXPECT_TRUE(is_flat_rectangle(testing::grid_mesh(5, 9, 0.1)));
  // Its sides and centre: a 0.4 x 0.8 m grid from (1, 2, 3), turned and tilted.
  TriMesh tilted = testing::grid_mesh(5, 9, 0.1, 3.0, 1.0, 2.0);
  const Isometry turn(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  for (Eigen::Index v = 0; v < tilted.vertices.rows(); ++v) {
    tilted.vertices.row(v) = (turn * tilted.vertices.row(v).transpose()).transpose();
  }
  const std::optional<FlatRectangle> fit = fit_flat_rectangle(tilted);
  ASSERT_TRUE(fit.has_value());
  const double lo = std::min(fit->length_u, fit->length_v);
  const double hi = std::max(fit->length_u, fit->length_v);
  EXPECT_NEAR(lo, 0.4, 1e-9);
  EXPECT_NEAR(hi, 0.8, 1e-9);
  EXPECT_TRUE(fit->centre.isApprox(turn * Vec3(1.2, 2.4, 3.0), 1e-9));
  const Vec3 side = fit->length_u < fit->length_v ? fit->u : fit->v;  // the 0.4 m side
  EXPECT_NEAR(std::abs(side.dot(turn.linear() * Vec3::UnitX())), 1.0, 1e-9);
  EXPECT_NEAR(fit->u.dot(fit->v), 0.0, 1e-12);
  TriMesh l_shape = testing::grid_mesh(5, 5, 0.1);  // drop the triangles of one quadrant
  Triangles kept(0, 3);
  for (Eigen::Index f = 0; f < l_shape.faces.rows(); ++f) {
    bool quadrant = true;
    for (int k = 0; k < 3; ++k) {
      const Eigen::RowVector3d x = l_shape.vertices.row(l_shape.faces(f, k));
      quadrant = quadrant && x(0) >= 0.2 - 1e-9 && x(1) >= 0.2 - 1e-9;
    }
    if (quadrant) continue;
    kept.conservativeResize(kept.rows() + 1, 3);
    kept.row(kept.rows() - 1) = l_shape.faces.row(f);
  }
  l_shape.faces = kept;
  EXPECT_FALSE(is_flat_rectangle(l_shape));
  EXPECT_FALSE(fit_flat_rectangle(l_shape).has_value());
  // The bundled towel is a flat rectangle (staggered rows); the skirt is not.
  EXPECT_TRUE(is_flat_rectangle(load_mesh(HOOD_SOURCE_DIR "/data/garments/towel.obj")));
  EXPECT_FALSE(is_flat_rectangle(load_mesh(HOOD_SOURCE_DIR "/data/garments/skirt.obj")));
}

TEST(Peers, SceneOfTheProject) {
  // The towel: two pin sets on the grippers, no body. The cape: one pin set on the chest, one
  // body part per mannequin link with geometry.
  const SceneModel towel =
      SceneModel::build(SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/towel.yaml"));
  const PeerScene t = peer_scene(towel, 0);
  EXPECT_EQ(t.pins.size(), 2u);
  EXPECT_TRUE(t.body.empty());
  EXPECT_EQ(t.rest.num_vertices(), 1612);
  EXPECT_THROW(peer_scene(towel, 1), Error);
  const SceneModel cape =
      SceneModel::build(SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/cape.yaml"));
  const PeerScene c = peer_scene(cape, 0);
  EXPECT_EQ(c.body.size(), 17u);
  int vertices = 0;
  for (const auto& part : c.body) vertices += part.mesh.num_vertices();
  EXPECT_EQ(vertices, cape.body->num_vertices());
  // The parts at their rest frames are the scene's rest body.
  const auto rest = rest_frame(cape);
  int row = 0;
  double worst = 0;
  for (const auto& part : c.body) {
    for (int v = 0; v < part.mesh.num_vertices(); ++v, ++row) {
      const Vec3 x = rest.frames[static_cast<size_t>(part.frame)] *
                     Vec3(part.mesh.vertices.row(v).transpose());
      worst = std::max(worst, (x - Vec3(cape.body_rest.row(row).transpose())).norm());
    }
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Peers, CompareAgainstNewtonOnAFewFrames) {
  // The comparison on the towel for 3 frames: Newton is its own reference (0 mm), the peers run.
  SceneConfig config = SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/towel.yaml");
  const SceneModel model = SceneModel::build(config);
  std::vector<BodyFrame> frames(4, rest_frame(model));
  CompareOptions o;
  o.frames = 3;
  o.compare_frames = {1};
  // newton50: the scene's own cap (50), so the very same steps; newton1: one iteration each.
  o.methods = {"newton", "newton50", "newton1", "bullet", "mujoco"};
  const CaseResult c = compare_case(model, 0, frames, o);
  ASSERT_EQ(c.methods.size(), 5u);
  EXPECT_EQ(c.methods[0].method, "newton");
  EXPECT_EQ(c.methods[0].rms_mm.front(), 0.0);
  EXPECT_EQ(c.methods[1].rms_mm.back(), 0.0);
  EXPECT_GT(c.methods[2].rms_mm.back(), 0.0);
  EXPECT_NE(c.methods[2].note.find("after 1 iteration"), std::string::npos) << c.methods[2].note;
  for (const auto& r : c.methods) {
    SCOPED_TRACE(r.method);
    EXPECT_TRUE(r.applicable) << r.note;
    EXPECT_EQ(r.frames, 3);
    EXPECT_EQ(r.nan_frames, 0);
    EXPECT_TRUE(std::isfinite(r.rms_mm.back()));
    EXPECT_TRUE(std::isnan(r.max_penetration));  // no body
  }
  EXPECT_NE(compare_json({c}, "cmd", "machine").find("\"rms_to_newton_mm\""), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(compare_json({c}, "cmd", "machine")).at("run").count("blas"), 0u);
  EXPECT_EQ(nlohmann::json::parse(compare_json({c}, "cmd", "machine", {{"threads", 1}}))
                .at("run")
                .at("blas")
                .at("threads"),
            1);
  EXPECT_NE(compare_csv({c}).find("towel"), std::string::npos);

  // The plot: one panel, converged Newton as its time mark, a labelled point per other method.
  const std::vector<PlotPanel> plot = compare_plot({c});
  ASSERT_EQ(plot.size(), 1u);
  ASSERT_EQ(plot[0].x_marks.size(), 1u);
  EXPECT_EQ(plot[0].x_marks[0].first, c.methods[0].median_ms);
  EXPECT_EQ(plot[0].labels, (std::vector<std::string>{"newton50", "newton1", "bullet", "mujoco"}));
  EXPECT_TRUE(plot[0].log_x && plot[0].log_y && plot[0].scatter);

  o.methods = {"newton", "newtonX"};
  EXPECT_THROW(compare_case(model, 0, frames, o), Error);
}

TEST(Peers, TruncatedNewtonIsOneSolveOfKIterationsPerStep) {
  // The scene's refresh and substeps would each add solves to a step: newtonK turns both off.
  const SceneModel model =
      SceneModel::build(SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/cape.yaml"));
  ASSERT_GT(model.config.newton.contact_rounds, 0);
  ASSERT_GT(model.config.substeps.max, 1);
  const SceneModel capped = truncated_newton_model(model, 3);
  EXPECT_EQ(capped.config.newton.max_iterations, 3);
  EXPECT_EQ(capped.config.newton.contact_rounds, 0);
  EXPECT_EQ(capped.config.substeps.max, 1);
  EXPECT_EQ(capped.config.newton.relative_tolerance, model.config.newton.relative_tolerance);
  EXPECT_THROW(truncated_newton_model(model, 0), Error);
}

TEST(Peers, SeveralNetworkModelsRunInOneComparison) {
  // Two of the committed models on the towel for 2 frames: one method each, labelled.
  const std::vector<NetworkWeights> w =
      network_weights({HOOD_SOURCE_DIR "/models/default/model.safetensors",
                       "tiny=" HOOD_SOURCE_DIR "/models/small/model.safetensors"});
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].label, "default");
  EXPECT_EQ(w[1].label, "tiny");
  EXPECT_EQ(w[1].path, HOOD_SOURCE_DIR "/models/small/model.safetensors");
  const SceneConfig config = SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/towel.yaml");
  const SceneModel model = SceneModel::build(config);
  std::vector<std::unique_ptr<SceneModel>> nets;
  CompareOptions o;
  o.frames = 2;
  o.compare_frames = {1};
  o.methods = {"newton", "network"};
  // Each model alone, then each with one Newton iteration from its step.
  for (const auto& [label, scene] : network_run_scenes(config, w, {1}, HOOD_SOURCE_DIR)) {
    nets.push_back(std::make_unique<SceneModel>(SceneModel::build(scene)));
    o.networks.push_back({label, nets.back().get()});
  }
  ASSERT_EQ(o.networks.size(), 4u);
  EXPECT_EQ(nets[0]->config.network.refine_iterations, 0);
  EXPECT_EQ(nets[3]->config.network.refine_iterations, 1);
  const CaseResult c = compare_case(model, 0, std::vector<BodyFrame>(3, rest_frame(model)), o);
  ASSERT_EQ(c.methods.size(), 5u);
  EXPECT_EQ(c.methods[1].method, "network:default");
  EXPECT_EQ(c.methods[2].method, "network:tiny");
  EXPECT_EQ(c.methods[3].method, "network:default+newton1");
  EXPECT_EQ(c.methods[4].method, "network:tiny+newton1");
  for (size_t i = 1; i < 5; ++i) {
    EXPECT_EQ(c.methods[i].frames, 2);
    EXPECT_NE(c.methods[i].note.find(w[(i - 1) % 2].path), std::string::npos) << c.methods[i].note;
    EXPECT_NE(c.methods[i].note.find(i < 3 ? "0 Newton iteration" : "1 Newton iteration"),
              std::string::npos)
        << c.methods[i].note;
    EXPECT_GT(c.methods[i].rms_mm.back(), 0.0);  // a network step is not Newton's
  }
  // The two models differ, so do their rollouts, and the iteration changes each one's.
  EXPECT_NE(c.methods[1].rms_mm.back(), c.methods[2].rms_mm.back());
  EXPECT_NE(c.methods[1].rms_mm.back(), c.methods[3].rms_mm.back());
  EXPECT_NE(c.methods[2].rms_mm.back(), c.methods[4].rms_mm.back());
  // One model keeps "network", its refined run "network+newtonK"; K must be in [1, 100].
  const std::vector<NetworkWeights> one =
      network_weights({HOOD_SOURCE_DIR "/models/default/model.safetensors"});
  const auto single = network_run_scenes(config, one, {2}, HOOD_SOURCE_DIR);
  ASSERT_EQ(single.size(), 2u);
  EXPECT_EQ(single[0].first, "");
  EXPECT_EQ(single[1].first, "+newton2");
  EXPECT_EQ(single[1].second.network.refine_iterations, 2);
  {
    CompareOptions so = o;
    std::vector<std::unique_ptr<SceneModel>> single_nets;
    so.networks.clear();
    for (const auto& [label, scene] : single) {
      single_nets.push_back(std::make_unique<SceneModel>(SceneModel::build(scene)));
      so.networks.push_back({label, single_nets.back().get()});
    }
    so.frames = 1;
    const CaseResult sc = compare_case(model, 0, std::vector<BodyFrame>(2, rest_frame(model)), so);
    ASSERT_EQ(sc.methods.size(), 3u);
    EXPECT_EQ(sc.methods[1].method, "network");
    EXPECT_EQ(sc.methods[2].method, "network+newton2");
  }
  // --line-search: one more run of each model, line-searched, after the refined ones.
  const auto searched = network_run_scenes(config, w, {3}, HOOD_SOURCE_DIR, true);
  ASSERT_EQ(searched.size(), 6u);
  EXPECT_EQ(searched[4].first, "default+ls");
  EXPECT_EQ(searched[5].first, "tiny+ls");
  for (size_t i = 0; i < searched.size(); ++i) {
    EXPECT_EQ(searched[i].second.network.line_search, i >= 4) << searched[i].first;
    EXPECT_EQ(searched[i].second.network.refine_iterations, i == 2 || i == 3 ? 3 : 0)
        << searched[i].first;
  }
  {
    CompareOptions lo = o;
    lo.networks.clear();
    lo.frames = 1;
    const SceneModel ls_model = SceneModel::build(searched[4].second);
    lo.networks.push_back({searched[4].first, &ls_model});
    const CaseResult lc = compare_case(model, 0, std::vector<BodyFrame>(2, rest_frame(model)), lo);
    ASSERT_EQ(lc.methods.size(), 2u);
    EXPECT_EQ(lc.methods[1].method, "network:default+ls");
    EXPECT_NE(lc.methods[1].note.find("line-searched"), std::string::npos) << lc.methods[1].note;
  }
  EXPECT_THROW(network_run_scenes(config, one, {0}, HOOD_SOURCE_DIR), Error);
  EXPECT_THROW(network_run_scenes(config, one, {101}, HOOD_SOURCE_DIR), Error);
  // The table's columns stay aligned past the longest method name: the second column (ms per
  // frame) ends at the same place on the header and on every method's line.
  std::istringstream table(compare_table({c}));
  std::vector<size_t> ends;
  for (std::string line; std::getline(table, line);) {
    if (line.rfind("  ", 0) != 0) continue;
    const size_t first = line.find_first_not_of(' ');
    const size_t gap = line.find(' ', first);
    const size_t second = line.find_first_not_of(' ', gap);
    ends.push_back(line.find(' ', second));
  }
  ASSERT_EQ(ends.size(), 6u);  // header, newton, four network runs
  for (size_t e : ends) EXPECT_EQ(e, ends.front());

  // One model keeps the method name of earlier results; bad entries name the entry.
  EXPECT_EQ(network_weights({"models/small/model.safetensors"})[0].label, "");
  EXPECT_EQ(network_weights({"model.safetensors"})[0].path, "model.safetensors");
  EXPECT_THROW(network_weights({"model.safetensors", "models/a/model.safetensors"}), Error);
  EXPECT_THROW(network_weights({"x="}), Error);
  try {
    network_weights({"models/a/m.safetensors", "other/a/m.safetensors"});
    FAIL() << "no error for two labels 'a'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'a'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth::peers
