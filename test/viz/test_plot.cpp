// Plots: curves and labelled points on linear and log axes, written as PNG and read back with
// libpng.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "../common/temp_dir.h"
#include "hood_cloth/viz/plot.h"

namespace hood_cloth {
namespace {

PlotPanel curve_panel(const std::string& title, std::vector<double> x, std::vector<double> y) {
  PlotPanel p;
  p.title = title;
  p.x = std::move(x);
  p.y = std::move(y);
  return p;
}

// Pixels of `image` equal to `rgb`.
int count_color(const Image& image, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  int n = 0;
  for (size_t i = 0; i + 2 < image.rgb.size(); i += 3) {
    n += image.rgb[i] == r && image.rgb[i + 1] == g && image.rgb[i + 2] == b;
  }
  return n;
}

TEST(Plot, CurvesAndLabelledPointsOnLogAxes) {
  const PlotPanel curve = curve_panel("loss", {0, 1, 2, 3}, {4, 3, 2.5, 2});
  PlotPanel points;
  points.title = "error against time";
  points.scatter = true;
  points.log_x = points.log_y = true;
  points.x = {0.5, 20, 300, 5000};
  points.y = {0.3, 8, -1, std::numeric_limits<double>::quiet_NaN()};  // the last two: not drawn
  points.labels = {"a", "b", "c", "d"};
  points.x_marks = {{1000, "ref"}};
  const Image image = plot_image({curve, points, curve_panel("empty", {}, {})}, 2, 300, 200);
  EXPECT_EQ(image.width, 600);
  EXPECT_EQ(image.height, 400);
  // Points 0 and 1 have their own marker colours (7x7 squares plus their labels); points 2
  // (y <= 0 on a log axis) and 3 (NaN) are left out.
  EXPECT_GE(count_color(image, 31, 119, 180), 49);
  EXPECT_GE(count_color(image, 214, 39, 40), 49);
  EXPECT_EQ(count_color(image, 44, 160, 44), 0);
  EXPECT_EQ(count_color(image, 255, 127, 14), 0);
  EXPECT_THROW(plot_image({curve}, 1, 50, 50), Error);
  // Degenerate ranges draw (and end): a flat curve, values a denormal apart, the largest doubles.
  const double tiny = std::numeric_limits<double>::denorm_min(),
               huge = std::numeric_limits<double>::max();
  EXPECT_EQ(
      plot_image({curve_panel("flat", {1, 2}, {3, 3}), curve_panel("tiny", {0, tiny}, {0, tiny}),
                  curve_panel("huge", {-huge, huge}, {-huge, huge})})
          .width,
      3 * 420);
}

TEST(Plot, WritesAPngAtomically) {
  testing::TempDir dir;
  const std::string path = dir.file("p.png");
  write_plot_png(path, {curve_panel("loss", {0, 1, 2, 3}, {4, 3, 2.5, 2})}, 1, 200, 120);
  png_image read{};
  read.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&read, path.c_str())) << read.message;
  EXPECT_EQ(read.width, 200u);
  EXPECT_EQ(read.height, 120u);
  png_image_free(&read);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  // A path that cannot be written: an error naming it, and nothing left behind.
  const std::string bad = dir.file("no_such_dir/p.png");
  try {
    write_plot_png(bad, {curve_panel("loss", {0, 1}, {1, 2})});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
