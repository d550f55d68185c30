// A small software rasteriser (z-buffer, Lambert shading, supersampled) for pictures of scenes in
// the docs and for quick looks without a display. Not a real-time viewer: rviz is.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// An RGB image, 8 bits per channel, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3
};

/// One mesh to draw: positions (world, m), triangles, an RGB colour in [0, 1].
struct RenderMesh {
  const Points* vertices = nullptr;
  const Triangles* faces = nullptr;
  Eigen::Vector3f color = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
};

/// A pinhole camera looking from `eye` at `target`, z-up.
struct Camera {
  Vec3 eye = Vec3(3.0, -1.5, 1.4);
  Vec3 target = Vec3(0.0, 0.0, 0.9);
  double vertical_fov_deg = 35.0;
  int width = 640, height = 800;
  int supersample = 2;  ///< rendered at this many times the size, then averaged
};

/// Draws `meshes` (both faces of each triangle lit) over a light grey background.
/// Throws Error on invalid camera settings or meshes with out-of-range indices.
Image render(const std::vector<RenderMesh>& meshes, const Camera& camera);

/// Writes `image` as PNG. Throws Error naming `path` when it cannot be written.
void write_png(const Image& image, const std::string& path);

/// Side by side: the images (same height) left to right.
Image concat_horizontal(const std::vector<Image>& images);

}  // namespace hood_cloth
