// The default garments: tubes and a cape shaped by the mannequin's horizontal sections at rest,
// and a towel, each triangulated in staggered rows of near-equilateral triangles.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "hood_cloth/assets/default_scene.h"
#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth::assets {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRowSpacing = 0.8660254037844386;  // sqrt(3)/2: equilateral rows, per edge

// A mannequin solid whose axis is vertical at rest: its horizontal sections are axis-aligned
// ellipses.
struct VerticalSolid {
  std::string link;
  CapsuleShape shape;
  Isometry world;  // scaled canonical frame -> world, rest configuration

  // Section at world height z: centre (cx, cy), semi-axes a (along x), b (along y). False when
  // the plane misses the solid.
  bool section(double z, double& cx, double& cy, double& a, double& b) const {
    const double zc = (z - world.translation().z()) / world.linear()(2, 2) / shape.scale.z();
    const double rho = shape.radius_at(zc);
    if (rho <= 0) return false;
    cx = world.translation().x();
    cy = world.translation().y();
    a = shape.scale.x() * rho;
    b = shape.scale.y() * rho;
    return true;
  }
};

std::vector<VerticalSolid> vertical_solids(const Mannequin& m,
                                           const std::vector<std::string>& links) {
  const auto poses =
      m.link_poses(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.joints.size())), m.rest_root);
  std::vector<VerticalSolid> out;
  for (const auto& name : links) {
    const int i = m.link_index(name);
    if (i < 0 || !m.links[static_cast<size_t>(i)].has_geometry) {
      throw Error(fmt::format("garment design: '{}' is not a mannequin link with geometry", name));
    }
    VerticalSolid s{name, m.links[static_cast<size_t>(i)].shape, Isometry::Identity()};
    s.world = poses[static_cast<size_t>(i)] * s.shape.placement;
    const Mat3 r = s.world.linear();
    // Sections are ellipses along the world axes only when the solid's axes are the world's (up
    // to sign).
    if (std::abs(std::abs(r(2, 2)) - 1) > 1e-9 || std::abs(std::abs(r(0, 0)) - 1) > 1e-9) {
      throw Error(fmt::format("garment design: link '{}' is not vertical at rest", name));
    }
    out.push_back(s);
  }
  return out;
}

// A garment whose horizontal rows are (arcs of) ellipses centred on (x0, 0): semi-axes a(z)
// along x and b(z) along y, sampled densely from the top down.
struct Profile {
  double x0 = 0;
  std::vector<double> z, a, b;
};

struct TubeDesign {
  double z_top = 0, z_bottom = 0;   // m, world
  double clearance = 0;             // m, horizontal gap to the body sections
  double flare_a = 0, flare_b = 0;  // m of extra semi-axis per m below z_top
  double edge = 0;                  // m, target edge length
  std::vector<std::string> links;   // the solids the garment must clear
};

// Designs the profile: at each height the smallest ellipse (of the sections' own aspect) that
// holds every body section within +-1.5 cm of that height pushed out by the clearance; then
// never narrower than anything above it (garments hang), flared, smoothed, and raised again by
// the largest amount smoothing took off, so the clearance holds everywhere.
Profile design_profile(const Mannequin& m, const TubeDesign& d) {
  const auto solids = vertical_solids(m, d.links);
  constexpr double kStep = 0.002, kWindow = 0.015;
  constexpr int kSectionSamples = 96;
  Profile p;
  const int n = static_cast<int>(std::lround((d.z_top - d.z_bottom) / kStep)) + 1;
  // Offset section points of all solids near height z.
  std::vector<Eigen::Vector2d> pts;
  auto gather = [&](double z) {
    pts.clear();
    for (const double dz : {-kWindow, -kWindow / 2, 0.0, kWindow / 2, kWindow}) {
      for (const auto& s : solids) {
        double cx, cy, a, b;
        if (!s.section(z + dz, cx, cy, a, b)) continue;
        for (int k = 0; k < kSectionSamples; ++k) {
          const double t = 2 * kPi * k / kSectionSamples;
          const Eigen::Vector2d normal =
              Eigen::Vector2d(b * std::cos(t), a * std::sin(t)).normalized();
          pts.emplace_back(Eigen::Vector2d(cx + a * std::cos(t), cy + b * std::sin(t)) +
                           d.clearance * normal);
        }
      }
    }
  };
  gather(d.z_top);
  if (pts.empty()) throw Error("garment design: the top row misses the body");
  double xmin = pts[0].x(), xmax = pts[0].x();
  for (const auto& q : pts) {
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
  }
  p.x0 = 0.5 * (xmin + xmax);

  std::vector<double> need_a(n, 0.0), need_b(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const double z = d.z_top - (d.z_top - d.z_bottom) * i / (n - 1);
    p.z.push_back(z);
    gather(z);
    double a0 = 0, b0 = 0;
    for (const auto& q : pts) {
      a0 = std::max(a0, std::abs(q.x() - p.x0));
      b0 = std::max(b0, std::abs(q.y()));
    }
    if (a0 > 0 && b0 > 0) {  // else no body at this height: the rows above decide
      double scale = 0;
      for (const auto& q : pts) {
        scale = std::max(scale, std::hypot((q.x() - p.x0) / a0, q.y() / b0));
      }
      need_a[i] = scale * a0;
      need_b[i] = scale * b0;
    }
    if (i > 0) {  // hanging: never narrower than above
      need_a[i] = std::max(need_a[i], need_a[i - 1]);
      need_b[i] = std::max(need_b[i], need_b[i - 1]);
    }
  }
  auto finish = [&](const std::vector<double>& need, double flare) {
    std::vector<double> want(n), smooth(n);
    for (int i = 0; i < n; ++i) want[i] = need[i] + flare * (d.z_top - p.z[i]);
    const int half = static_cast<int>(std::lround(0.025 / kStep));
    double lift = 0;
    for (int i = 0; i < n; ++i) {
      const int k = std::min({half, i, n - 1 - i});  // symmetric window, shrinking at the ends
      double sum = 0;
      for (int j = i - k; j <= i + k; ++j) sum += want[j];
      smooth[i] = sum / (2 * k + 1);
      lift = std::max(lift, want[i] - smooth[i]);
    }
    for (double& v : smooth) v += lift;
    return smooth;
  };
  p.a = finish(need_a, d.flare_a);
  p.b = finish(need_b, d.flare_b);
  return p;
}

// Rows at even arc length along the garment's meridian (mean of the semi-axes), spaced for
// equilateral triangles of edge `edge`: (z, a, b) per row, top first.
std::vector<Eigen::Vector3d> row_levels(const Profile& p, double edge) {
  const size_t n = p.z.size();
  std::vector<double> s(n, 0.0);
  for (size_t i = 1; i < n; ++i) {
    const double dr = 0.5 * (p.a[i] + p.b[i] - p.a[i - 1] - p.b[i - 1]);
    s[i] = s[i - 1] + std::hypot(p.z[i] - p.z[i - 1], dr);
  }
  const int rows = std::max(2, static_cast<int>(std::lround(s.back() / (edge * kRowSpacing))) + 1);
  std::vector<Eigen::Vector3d> out;
  for (int r = 0; r < rows; ++r) {
    const double target = s.back() * r / (rows - 1);
    const size_t hi = std::min(
        n - 1, static_cast<size_t>(std::lower_bound(s.begin(), s.end(), target) - s.begin()));
    const size_t lo = hi == 0 ? 0 : hi - 1;
    const double w = s[hi] > s[lo] ? (target - s[lo]) / (s[hi] - s[lo]) : 0.0;
    auto lerp = [&](const std::vector<double>& v) { return (1 - w) * v[lo] + w * v[hi]; };
    out.emplace_back(lerp(p.z), lerp(p.a), lerp(p.b));
  }
  return out;
}

void flip_faces(TriMesh& mesh) { mesh.faces.col(1).swap(mesh.faces.col(2)); }

std::vector<int> row_indices(const std::vector<std::vector<Vec3>>& rows, size_t row) {
  int first = 0;
  for (size_t r = 0; r < row; ++r) first += static_cast<int>(rows[r].size());
  std::vector<int> ids(rows[row].size());
  for (size_t j = 0; j < ids.size(); ++j) ids[j] = first + static_cast<int>(j);
  return ids;
}

// A tube of closed elliptical rings; pins the top ring to `frame`.
GarmentAsset make_tube(const Mannequin& m, const std::string& name, const TubeDesign& d,
                       const std::string& pin_name, const std::string& frame) {
  const Profile p = design_profile(m, d);
  std::vector<std::vector<Vec3>> rows;
  const auto levels = row_levels(p, d.edge);
  for (size_t r = 0; r < levels.size(); ++r) {
    const EllipseArc ring(levels[r].y(), levels[r].z(), 0.0, 2 * kPi);
    const int count = std::max(8, static_cast<int>(std::lround(ring.length() / d.edge)));
    const double offset = 0.5 * static_cast<double>(r % 2);  // stagger neighbouring rings
    std::vector<Vec3> row;
    for (int j = 0; j < count; ++j) {
      const Eigen::Vector2d q = ring.point_at(ring.length() * (j + offset) / count);
      row.emplace_back(p.x0 + q.x(), q.y(), levels[r].x());
    }
    rows.push_back(std::move(row));
  }
  GarmentAsset g;
  g.name = name;
  g.rest = stitch_rows(rows, true, name);
  flip_faces(g.rest);  // rings run counter-clockwise, top down: flip to face outwards
  g.pins.push_back({pin_name, frame, row_indices(rows, 0)});
  return g;
}

// Points along an open row of length `length`, `intervals` even spaces; odd rows are shifted
// half a space and keep both ends, so the sheet's side edges stay straight.
std::vector<double> open_row_stations(double length, int intervals, bool odd) {
  std::vector<double> s;
  if (!odd) {
    for (int j = 0; j <= intervals; ++j) s.push_back(length * j / intervals);
  } else {
    s.push_back(0.0);
    for (int j = 0; j < intervals; ++j) s.push_back(length * (j + 0.5) / intervals);
    s.push_back(length);
  }
  return s;
}

// The cape: arcs of the profile's ellipses over the back, +-half_angle about -x.
GarmentAsset make_cape(const Mannequin& m, const TubeDesign& d, double half_angle) {
  const Profile p = design_profile(m, d);
  std::vector<std::vector<Vec3>> rows;
  const auto levels = row_levels(p, d.edge);
  for (size_t r = 0; r < levels.size(); ++r) {
    const EllipseArc arc(levels[r].y(), levels[r].z(), kPi - half_angle, kPi + half_angle);
    // Rounded down, so stations are at least an edge apart: the half triangles at the side
    // edges are then no flatter than 30-60-90, except where the cape widens fast.
    const int intervals = std::max(2, static_cast<int>(std::floor(arc.length() / d.edge)));
    std::vector<Vec3> row;
    for (const double s : open_row_stations(arc.length(), intervals, r % 2 == 1)) {
      const Eigen::Vector2d q = arc.point_at(s);
      row.emplace_back(p.x0 + q.x(), q.y(), levels[r].x());
    }
    rows.push_back(std::move(row));
  }
  GarmentAsset g;
  g.name = "cape";
  g.rest = stitch_rows(rows, false, g.name);
  flip_faces(g.rest);
  g.pins.push_back({"shoulders", "chest", row_indices(rows, 0)});
  return g;
}

// The towel: a flat 0.5 m square in the plane x = 1 between the grippers' rest poses, hanging
// down from them; the vertices within 3.5 cm of each top corner follow its gripper (a gripper's
// fingers close on a corner, not on a point: with 1.5 cm, 4 vertices, the edges at the grip
// carried the towel's weight at up to 37% stretch).
GarmentAsset make_towel() {
  constexpr double kSide = 0.5, kIntervals = 36, kGrip = 0.035;
  const auto grippers = gripper_rest_poses();
  const Vec3 left = grippers[0].second.translation(), right = grippers[1].second.translation();
  const int rows_count =
      static_cast<int>(std::lround(kSide / (kSide / kIntervals * kRowSpacing))) + 1;
  std::vector<std::vector<Vec3>> rows;
  for (int r = 0; r < rows_count; ++r) {
    const double drop = kSide * r / (rows_count - 1);
    std::vector<Vec3> row;
    for (const double s : open_row_stations(kSide, static_cast<int>(kIntervals), r % 2 == 1)) {
      const double w = s / kSide;  // from the left corner (+y) to the right one
      row.push_back((1 - w) * left + w * right - drop * Vec3::UnitZ());
    }
    rows.push_back(std::move(row));
  }
  GarmentAsset g;
  g.name = "towel";
  g.rest = stitch_rows(rows, false, g.name);  // rows run towards -y, downwards: normals +x
  for (size_t c = 0; c < 2; ++c) {
    PinSet pin{c == 0 ? "left_corner" : "right_corner", grippers[c].first, {}};
    const Vec3 corner = grippers[c].second.translation();
    for (int v = 0; v < g.rest.num_vertices(); ++v) {
      if ((g.rest.vertices.row(v).transpose() - corner).norm() < kGrip) pin.vertices.push_back(v);
    }
    g.pins.push_back(pin);
  }
  return g;
}

// Renumbers the vertices in the order the triangles first use them. load_mesh() keeps an OBJ's
// vertex order, and so does a loader that builds vertices face corner by face corner and then
// welds them (assimp's OBJ importer), on a file in this order: the pin indices stay valid
// through an OBJ round trip whichever reads it.
void number_by_first_use(GarmentAsset& g) {
  const int n = g.rest.num_vertices();
  std::vector<int> new_index(static_cast<size_t>(n), -1);
  int next = 0;
  for (int f = 0; f < g.rest.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& id = new_index[static_cast<size_t>(g.rest.faces(f, k))];
      if (id < 0) id = next++;
    }
  }
  if (next != n)
    throw Error(fmt::format("garment '{}': {} vertices on no triangle", g.name, n - next));
  Points x(n, 3);
  for (int v = 0; v < n; ++v) x.row(new_index[static_cast<size_t>(v)]) = g.rest.vertices.row(v);
  g.rest.vertices = std::move(x);
  for (int f = 0; f < g.rest.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k)
      g.rest.faces(f, k) = new_index[static_cast<size_t>(g.rest.faces(f, k))];
  }
  for (auto& pin : g.pins) {
    for (int& v : pin.vertices) v = new_index[static_cast<size_t>(v)];
    std::sort(pin.vertices.begin(), pin.vertices.end());
  }
}

Material material(double area_density, double mu, double lambda, double bending) {
  Material mat;
  mat.area_density = area_density;
  mat.mu = mu;
  mat.lambda = lambda;
  mat.bending = bending;
  return mat;
}

}  // namespace

std::vector<std::pair<std::string, Isometry>> gripper_rest_poses() {
  Isometry left = Isometry::Identity(), right = Isometry::Identity();
  left.translation() = Vec3(1.0, 0.25, 1.3);
  right.translation() = Vec3(1.0, -0.25, 1.3);
  return {{kGripperLeft, left}, {kGripperRight, right}};
}

std::vector<GarmentAsset> make_default_garments() {
  const Mannequin m = make_mannequin();
  std::vector<GarmentAsset> out;

  TubeDesign skirt;
  skirt.z_top = 1.00;
  skirt.z_bottom = 0.52;
  skirt.clearance = 0.01;
  skirt.flare_a = skirt.flare_b = 0.25;
  skirt.edge = 0.018;
  skirt.links = {"pelvis", "abdomen", "left_thigh", "right_thigh"};
  out.push_back(make_tube(m, "skirt", skirt, "waistband", "pelvis"));
  out.back().description =
      "A-line skirt from the waist (1.00 m) to above the knees (0.52 m); the waistband ring "
      "follows the pelvis. Light woven cotton.";
  out.back().material = material(0.15, 23600.0, 44400.0, 2.0e-5);

  TubeDesign top;
  top.z_top = 1.27;
  top.z_bottom = 0.95;
  top.clearance = 0.01;
  top.flare_a = top.flare_b = 0.08;
  top.edge = 0.016;
  top.links = {"chest", "abdomen", "pelvis"};
  out.push_back(make_tube(m, "tube_top", top, "top_hem", "chest"));
  out.back().description =
      "Sleeveless tube top from under the arms (1.27 m) to the hips (0.95 m); the top hem "
      "follows the chest. Soft jersey knit.";
  out.back().material = material(0.18, 17000.0, 20000.0, 1.0e-5);

  TubeDesign cape;
  cape.z_top = 1.41;
  cape.z_bottom = 0.55;
  cape.clearance = 0.012;
  cape.flare_a = 0.08;
  cape.flare_b = 0.15;
  cape.edge = 0.02;
  cape.links = {"chest", "abdomen", "pelvis", "neck", "left_thigh", "right_thigh"};
  out.push_back(make_cape(m, cape, 62.0 * kPi / 180.0));
  out.back().description =
      "Cape over the back, 124 degrees around the body, from the shoulders (1.41 m) to below "
      "the knees (0.55 m); the top row follows the chest. Heavy wool.";
  out.back().material = material(0.35, 40000.0, 60000.0, 2.0e-4);

  out.push_back(make_towel());
  out.back().description =
      "0.5 m square towel hanging in the plane x = 1 m, its top corners held by gripper_left "
      "(+y) and gripper_right (-y). Linen tea towel.";
  // Light and as stiff as HOOD's training range allows (its largest mu and lambda): a heavy,
  // soft terry towel (0.45 kg/m^2, mu 30 kPa) stretched 33-37% at the grips in the wave.
  out.back().material = material(0.2, 63636.0, 93334.0, 1.0e-4);
  for (auto& g : out) number_by_first_use(g);
  return out;
}

void write_garment(const GarmentAsset& g, const std::string& out_dir) {
  namespace fs = std::filesystem;
  if (g.name.empty()) throw Error(fmt::format("{}: a garment without a name", out_dir));
  for (const auto& pin : g.pins) {
    for (const int v : pin.vertices) {
      if (v < 0 || v >= g.rest.num_vertices()) {
        throw Error(fmt::format("garment '{}': pin set '{}' has vertex {} of {}", g.name, pin.name,
                                v, g.rest.num_vertices()));
      }
    }
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw Error(fmt::format("{}: cannot create folder: {}", out_dir, ec.message()));
  const std::string mesh_file = g.name + ".obj";
  save_mesh(g.rest, (fs::path(out_dir) / mesh_file).string());

  YAML::Emitter y;
  y.SetDoublePrecision(15);  // the shortest form of round values ("0.35", not 0.34999...)
  y << YAML::BeginMap;
  y << YAML::Key << "name" << YAML::Value << g.name;
  y << YAML::Key << "mesh" << YAML::Value << mesh_file;
  y << YAML::Key << "material" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "area_density" << YAML::Value << g.material.area_density;
  y << YAML::Key << "mu" << YAML::Value << g.material.mu;
  y << YAML::Key << "lambda" << YAML::Value << g.material.lambda;
  y << YAML::Key << "bending" << YAML::Value << g.material.bending;
  y << YAML::EndMap;
  y << YAML::Key << "pins" << YAML::Value << YAML::BeginSeq;
  for (const auto& pin : g.pins) {
    y << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << pin.name;
    y << YAML::Key << "frame" << YAML::Value << pin.frame;
    y << YAML::Key << "vertices" << YAML::Value << YAML::Flow << pin.vertices;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::EndMap;
  if (!y.good()) throw Error(fmt::format("garment '{}': YAML: {}", g.name, y.GetLastError()));
  const fs::path yaml = fs::path(out_dir) / (g.name + ".yaml");
  std::ofstream out(yaml, std::ios::binary);
  out << "# Generated by hood_cloth::assets::write_garment(); do not edit.\n"
      << "# " << g.description << "\n"
      << "# Rest mesh: world frame, mannequin at q = 0 with the pelvis at (0, 0, 0.95), grippers\n"
      << "# at rest. " << g.rest.num_vertices() << " vertices, " << g.rest.num_faces()
      << " triangles. Pin vertex indices refer to the OBJ's vertex order.\n"
      << y.c_str() << "\n";
  out.close();
  if (!out) throw Error(fmt::format("{}: cannot write the garment file", yaml.string()));
}

void write_default_scene(const std::string& data_dir) {
  namespace fs = std::filesystem;
  write_mannequin((fs::path(data_dir) / "mannequin").string());
  for (const auto& g : make_default_garments())
    write_garment(g, (fs::path(data_dir) / "garments").string());
}

}  // namespace hood_cloth::assets
