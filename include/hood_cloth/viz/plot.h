// Plots as PNG files with no plotting library: panels of curves (the trainer's loss curves) or of
// labelled points (run time against error), linear or log10 axes, a built-in 5x7 pixel font,
// written through libpng (render.h's write_png).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "hood_cloth/viz/render.h"

namespace hood_cloth {

/// One panel of a plot: the points (x[i], y[i]).
struct PlotPanel {
  std::string title;
  std::vector<double> x, y;
  /// false: a curve, drawn raw (light) and as a moving average (dark). true: one square marker
  /// per point, coloured by its index, with labels[i] (where given) beside it.
  bool scatter = false;
  std::vector<std::string> labels;
  /// log10 axes (whole decades); points with a value <= 0 on a log axis are left out.
  bool log_x = false, log_y = false;
  std::string x_label, y_label;  ///< axis captions (may be empty)
  /// Dashed vertical reference lines at these x, each with a caption at the top.
  std::vector<std::pair<double, std::string>> x_marks;
};

/// Renders the panels on a grid (`columns` wide, each panel panel_width x panel_height pixels,
/// at least 120 x 90) with axes, tick labels (auto range over the drawable values) and titles,
/// on white. Non-finite values are skipped. Throws Error for panels too small to draw.
Image plot_image(const std::vector<PlotPanel>& panels, int columns = 3, int panel_width = 420,
                 int panel_height = 260);

/// plot_image() written as PNG to `path` atomically (a temporary file renamed over it: an
/// interrupted write leaves any earlier file intact). Throws Error naming `path` when it cannot be
/// written.
void write_plot_png(const std::string& path, const std::vector<PlotPanel>& panels, int columns = 3,
                    int panel_width = 420, int panel_height = 260);

}  // namespace hood_cloth
