#include "hood_cloth/viz/render.h"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

namespace hood_cloth {

Image render(const std::vector<RenderMesh>& meshes, const Camera& camera) {
  if (camera.width <= 0 || camera.height <= 0 || camera.supersample < 1 ||
      !(camera.vertical_fov_deg > 0 && camera.vertical_fov_deg < 180)) {
    throw Error(fmt::format("render: invalid camera ({}x{}, supersample {}, fov {} deg)",
                            camera.width, camera.height, camera.supersample,
                            camera.vertical_fov_deg));
  }
  const int ss = camera.supersample;
  const int w = camera.width * ss, h = camera.height * ss;
  // Camera frame: forward f, right r, up u.
  const Vec3 f = (camera.target - camera.eye).normalized();
  const Vec3 r = f.cross(Vec3::UnitZ()).normalized();
  const Vec3 u = r.cross(f);
  const double focal = 0.5 * h / std::tan(0.5 * camera.vertical_fov_deg * M_PI / 180.0);
  const Vec3 key_light = (-f + 0.6 * u + 0.4 * r).normalized();

  std::vector<float> depth(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  std::vector<Eigen::Vector3f> color(static_cast<size_t>(w) * h,
                                     Eigen::Vector3f(0.93f, 0.93f, 0.95f));
  // Ground-like vertical gradient so the figure stands out.
  for (int y = 0; y < h; ++y) {
    const float t = static_cast<float>(y) / static_cast<float>(h);
    for (int x = 0; x < w; ++x)
      color[static_cast<size_t>(y) * w + x] =
          Eigen::Vector3f(0.96f, 0.96f, 0.97f) * (1 - 0.12f * t);
  }

  for (const auto& mesh : meshes) {
    const Points& v = *mesh.vertices;
    const Triangles& tris = *mesh.faces;
    // Project every vertex once: screen x, y and camera depth.
    std::vector<Eigen::Vector3d> screen(static_cast<size_t>(v.rows()));
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      const Vec3 d = v.row(i).transpose() - camera.eye;
      const double z = d.dot(f);
      screen[static_cast<size_t>(i)] =
          Eigen::Vector3d(0.5 * w + focal * d.dot(r) / z, 0.5 * h - focal * d.dot(u) / z, z);
    }
    for (Eigen::Index t = 0; t < tris.rows(); ++t) {
      const int a = tris(t, 0), b = tris(t, 1), c = tris(t, 2);
      if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= v.rows()) {
        throw Error(fmt::format("render: triangle {} has an index out of range", t));
      }
      const auto &p0 = screen[a], &p1 = screen[b], &p2 = screen[c];
      if (p0.z() <= 1e-3 || p1.z() <= 1e-3 || p2.z() <= 1e-3) continue;  // behind the camera
      const Vec3 n = (v.row(b) - v.row(a)).cross(v.row(c) - v.row(a)).transpose().normalized();
      // Two-sided Lambert with a key light and an ambient term.
      const double lambert = std::abs(n.dot(key_light));
      const float shade = static_cast<float>(0.25 + 0.75 * lambert);
      const Eigen::Vector3f rgb = mesh.color * shade;
      const double area =
          (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (p1.y() - p0.y());
      if (std::abs(area) < 1e-12) continue;
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x(), p1.x(), p2.x()}))));
      const int x1 =
          std::min(w - 1, static_cast<int>(std::ceil(std::max({p0.x(), p1.x(), p2.x()}))));
      const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p0.y(), p1.y(), p2.y()}))));
      const int y1 =
          std::min(h - 1, static_cast<int>(std::ceil(std::max({p0.y(), p1.y(), p2.y()}))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const double px = x + 0.5, py = y + 0.5;
          const double w0 = ((p1.x() - px) * (p2.y() - py) - (p2.x() - px) * (p1.y() - py)) / area;
          const double w1 = ((p2.x() - px) * (p0.y() - py) - (p0.x() - px) * (p2.y() - py)) / area;
          const double w2 = 1.0 - w0 - w1;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          // Perspective-correct depth: interpolate 1/z.
          const double inv_z = w0 / p0.z() + w1 / p1.z() + w2 / p2.z();
          const auto z = static_cast<float>(1.0 / inv_z);
          const size_t k = static_cast<size_t>(y) * w + x;
          if (z < depth[k]) {
            depth[k] = z;
            color[k] = rgb;
          }
        }
      }
    }
  }

  Image image;
  image.width = camera.width;
  image.height = camera.height;
  image.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx)
          sum += color[static_cast<size_t>(y * ss + sy) * w + x * ss + sx];
      }
      sum /= static_cast<float>(ss * ss);
      for (int ch = 0; ch < 3; ++ch) {
        image.rgb[(static_cast<size_t>(y) * image.width + x) * 3 + ch] =
            static_cast<std::uint8_t>(std::clamp(sum[ch], 0.0f, 1.0f) * 255.0f + 0.5f);
      }
    }
  }
  return image;
}

void write_png(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw Error(fmt::format("{}: cannot write an empty or inconsistent image", path));
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "wb"),
                                                       &std::fclose);
  if (!file) throw Error(fmt::format("{}: cannot open for writing", path));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(fmt::format("{}: libpng could not start", path));
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error(fmt::format("{}: libpng failed while writing", path));
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, image.rgb.data() + static_cast<size_t>(y) * image.width * 3);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

Image concat_horizontal(const std::vector<Image>& images) {
  Image out;
  if (images.empty()) return out;
  out.height = images.front().height;
  for (const auto& im : images) {
    if (im.height != out.height) throw Error("concat_horizontal: images differ in height");
    out.width += im.width;
  }
  out.rgb.resize(static_cast<size_t>(out.width) * out.height * 3);
  int x0 = 0;
  for (const auto& im : images) {
    for (int y = 0; y < im.height; ++y) {
      std::copy_n(im.rgb.data() + static_cast<size_t>(y) * im.width * 3, im.width * 3,
                  out.rgb.data() + (static_cast<size_t>(y) * out.width + x0) * 3);
    }
    x0 += im.width;
  }
  return out;
}

}  // namespace hood_cloth
