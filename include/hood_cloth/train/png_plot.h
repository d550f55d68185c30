// Loss curves as PNG files, with no plotting library: a minimal PNG encoder (8-bit RGB, zlib
// stream with fixed-Huffman deflate and run matches, CRC-32 and Adler-32) and a panel plotter
// with a built-in 5x7 pixel font.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hood_cloth {

/// The bytes of a PNG image of `width` x `height` pixels, `rgb` holding 3 bytes per pixel,
/// row by row from the top. Throws Error when the sizes do not match.
std::string encode_png(int width, int height, const std::vector<std::uint8_t>& rgb);

/// One panel of a plot: a curve y(x), drawn raw (light) and as a moving average (dark).
struct PlotPanel {
  std::string title;
  std::vector<double> x, y;
};

/// Renders the panels on a grid (`columns` wide, each panel panel_width x panel_height pixels)
/// with axes, tick labels (linear scale, auto range over the finite values) and titles, and
/// writes the PNG atomically to `path`. Throws Error naming `path` when it cannot be written.
void write_plot_png(const std::string& path, const std::vector<PlotPanel>& panels, int columns = 3,
                    int panel_width = 420, int panel_height = 260);

}  // namespace hood_cloth
