#include "hood_cloth/viz/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>

#include "hood_cloth/core/types.h"
#include "hood_cloth/viz/render.h"

namespace hood_cloth {
namespace {

// ---- drawing ----

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> rgb;
  Canvas(int width, int height) : w(width), h(height), rgb(3 * width * height, 255) {}
  void set(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), rgb.begin() + 3 * (y * w + x));
  }
  void line(double x0, double y0, double x1, double y1, std::array<std::uint8_t, 3> c) {
    // Off-canvas ends are clamped to a frame one canvas wide around it (so a segment costs at
    // most a few canvas sizes of steps); non-finite ends draw nothing.
    if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1))
      return;
    x0 = std::clamp(x0, -1.0 * w, 2.0 * w), x1 = std::clamp(x1, -1.0 * w, 2.0 * w);
    y0 = std::clamp(y0, -1.0 * h, 2.0 * h), y1 = std::clamp(y1, -1.0 * h, 2.0 * h);
    const int steps = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int s = 0; s <= steps; ++s) {
      const double t = static_cast<double>(s) / steps;
      set(static_cast<int>(std::lround(x0 + t * (x1 - x0))),
          static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
    }
  }
};

// 5x7 glyphs, one byte per row (bit 4 = leftmost column). Letters are drawn upper case.
const std::uint8_t* glyph(char ch) {
  static const std::uint8_t kDigits[10][7] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const std::uint8_t kLetters[26][7] = {
      {0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},
      {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},
      {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},
      {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},
      {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},
      {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},
      {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},
      {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},
      {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},
      {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},
      {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}};
  static const std::uint8_t kDot[7] = {0, 0, 0, 0, 0, 0x0C, 0x0C};
  static const std::uint8_t kMinus[7] = {0, 0, 0, 0x1F, 0, 0, 0};
  static const std::uint8_t kPlus[7] = {0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0};
  static const std::uint8_t kColon[7] = {0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0};
  static const std::uint8_t kSlash[7] = {0, 0x01, 0x02, 0x04, 0x08, 0x10, 0};
  static const std::uint8_t kUnder[7] = {0, 0, 0, 0, 0, 0, 0x1F};
  static const std::uint8_t kOpen[7] = {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02};
  static const std::uint8_t kClose[7] = {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08};
  static const std::uint8_t kEquals[7] = {0, 0, 0x1F, 0, 0x1F, 0, 0};
  static const std::uint8_t kSpace[7] = {0, 0, 0, 0, 0, 0, 0};
  if (ch >= '0' && ch <= '9') return kDigits[ch - '0'];
  const char up = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  if (up >= 'A' && up <= 'Z') return kLetters[up - 'A'];
  switch (ch) {
    case '.':
      return kDot;
    case '-':
      return kMinus;
    case '+':
      return kPlus;
    case ':':
      return kColon;
    case '/':
      return kSlash;
    case '_':
      return kUnder;
    case '(':
      return kOpen;
    case ')':
      return kClose;
    case '=':
      return kEquals;
    default:
      return kSpace;
  }
}

void text(Canvas& c, int x, int y, const std::string& s, int scale,
          std::array<std::uint8_t, 3> color) {
  for (char ch : s) {
    const std::uint8_t* g = glyph(ch);
    for (int r = 0; r < 7; ++r) {
      for (int col = 0; col < 5; ++col) {
        if (!(g[r] & (0x10 >> col))) continue;
        for (int sy = 0; sy < scale; ++sy) {
          for (int sx = 0; sx < scale; ++sx) c.set(x + col * scale + sx, y + r * scale + sy, color);
        }
      }
    }
    x += 6 * scale;
  }
}

int text_width(const std::string& s, int scale) { return static_cast<int>(s.size()) * 6 * scale; }

double nice_step(double range, int target) {
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) return m * mag;
  }
  return 10 * mag;
}

std::string tick_label(double v, double step) {
  if (v == 0.0) return "0";
  const double a = std::abs(v);
  if (a >= 1e-3 && a < 1e5 && step >= 1e-3)
    return fmt::format("{:.{}f}", v, std::max(0, static_cast<int>(-std::floor(std::log10(step)))));
  return fmt::format("{:.2e}", v);
}

// A pixel coordinate as int, rounded; clamped to +-2^20 (far off any canvas; NaN to the low
// end) so that the conversion is defined for any value.
int pixel_int(double v) {
  constexpr double kFar = 1 << 20;
  if (!(v > -kFar)) return -(1 << 20);
  if (v > kFar) return 1 << 20;
  return static_cast<int>(std::lround(v));
}

// One axis: the data range mapped to pixels [p0, p1], linear or log10.
struct Axis {
  bool log = false;
  double lo = 0, hi = 1, step = 1;  // in axis units (log10 of the value on a log axis)
  double p0 = 0, p1 = 1;
  // The value in axis units, NaN where it cannot be drawn (non-finite, or <= 0 on a log axis).
  double unit(double v) const {
    if (!std::isfinite(v) || (log && v <= 0)) return std::numeric_limits<double>::quiet_NaN();
    return log ? std::log10(v) : v;
  }
  double pixel(double u) const { return p0 + (u - lo) / (hi - lo) * (p1 - p0); }
  // Fits lo/hi/step to [a, b] (axis units): whole decades on a log axis, nice steps otherwise.
  void fit(double a, double b, bool pad_flat) {
    if (log) {
      lo = std::floor(a), hi = std::ceil(b);
      if (hi == lo) hi = lo + 1;
      step = 1;
      return;
    }
    if (b == a) {
      const double pad = pad_flat ? (a == 0 ? 1 : std::abs(a) * 0.1) : 0.5;
      a -= pad, b += pad;
    }
    step = nice_step(b - a, 4);
    if (!(step > 0) || !std::isfinite(step)) step = 1;  // a range too small or too large
    lo = std::floor(a / step) * step;
    hi = std::ceil(b / step) * step;
    if (!(hi > lo) || !std::isfinite(hi - lo)) lo = a, hi = a + step;
  }
  // The ticks, at most 64.
  std::vector<double> ticks() const {
    std::vector<double> t;
    for (double u = std::ceil(lo / step) * step; u <= hi + 0.5 * step && t.size() < 64; u += step)
      t.push_back(u);
    return t;
  }
  std::string label(double u) const {
    return log ? tick_label(std::pow(10.0, u), std::pow(10.0, u)) : tick_label(u, step);
  }
};

// Distinct marker colours, in order.
constexpr std::array<std::array<std::uint8_t, 3>, 8> kPalette{{{31, 119, 180},
                                                               {214, 39, 40},
                                                               {44, 160, 44},
                                                               {255, 127, 14},
                                                               {148, 103, 189},
                                                               {140, 86, 75},
                                                               {227, 119, 194},
                                                               {23, 190, 207}}};

void draw_panel(Canvas& c, int ox, int oy, int pw, int ph, const PlotPanel& p) {
  constexpr std::array<std::uint8_t, 3> kAxis{60, 60, 60}, kGrid{225, 225, 225},
      kRaw{170, 195, 235}, kSmooth{20, 70, 170}, kText{30, 30, 30}, kMark{120, 120, 120};
  const int left = ox + 78, right = ox + pw - 12, top = oy + (p.y_label.empty() ? 26 : 38),
            bottom = oy + ph - (p.x_label.empty() ? 26 : 36);
  text(c, ox + (pw - text_width(p.title, 2)) / 2, oy + 6, p.title, 2, kText);
  if (!p.y_label.empty()) text(c, ox + 4, oy + 26, p.y_label, 1, kText);
  if (!p.x_label.empty())
    text(c, (left + right - text_width(p.x_label, 1)) / 2, bottom + 20, p.x_label, 1, kText);
  Axis ax, ay;
  ax.log = p.log_x, ay.log = p.log_y;
  ax.p0 = left, ax.p1 = right, ay.p0 = bottom, ay.p1 = top;
  const size_t n = std::min(p.x.size(), p.y.size());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (size_t i = 0; i < n; ++i) {
    const double u = ax.unit(p.x[i]), v = ay.unit(p.y[i]);
    if (std::isnan(u) || std::isnan(v)) continue;
    x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, v), y1 = std::max(y1, v);
  }
  for (const auto& [x, label] : p.x_marks) {
    const double u = ax.unit(x);
    if (!std::isnan(u)) x0 = std::min(x0, u), x1 = std::max(x1, u);
  }
  c.line(left, top, left, bottom, kAxis);
  c.line(left, bottom, right, bottom, kAxis);
  if (!(x1 >= x0) || !(y1 >= y0)) {
    text(c, left + 10, (top + bottom) / 2, "no data", 1, kText);
    return;
  }
  ax.fit(x0, x1, false);
  ay.fit(y0, y1, true);
  for (const double y : ay.ticks()) {
    c.line(left + 1, ay.pixel(y), right, ay.pixel(y), kGrid);
    const std::string s = ay.label(y);
    text(c, left - 6 - text_width(s, 1), pixel_int(ay.pixel(y)) - 3, s, 1, kText);
  }
  for (const double x : ax.ticks()) {
    if (ax.log) c.line(ax.pixel(x), top, ax.pixel(x), bottom - 1, kGrid);
    c.line(ax.pixel(x), bottom, ax.pixel(x), bottom + 4, kAxis);
    const std::string s = ax.label(x);
    text(c, pixel_int(ax.pixel(x)) - text_width(s, 1) / 2, bottom + 8, s, 1, kText);
  }
  for (const auto& [x, label] : p.x_marks) {
    const double u = ax.unit(x);
    if (std::isnan(u)) continue;
    const int px = pixel_int(ax.pixel(u));
    for (int y = top; y < bottom; y += 6) c.line(px, y, px, std::min(y + 3, bottom - 1), kMark);
    text(c, px + 3, top + 2, label, 1, kMark);
  }
  if (p.scatter) {
    // One square marker per point, its label to the right (moved down past the labels drawn
    // before it where they would overlap), the colour by point.
    std::vector<std::array<int, 4>> boxes;  // x0, y0, x1, y1 of the labels drawn
    for (size_t i = 0; i < n; ++i) {
      const double u = ax.unit(p.x[i]), v = ay.unit(p.y[i]);
      if (std::isnan(u) || std::isnan(v)) continue;
      const int sx = pixel_int(ax.pixel(u)), sy = pixel_int(ay.pixel(v));
      const auto& color = kPalette[i % kPalette.size()];
      for (int dy = -3; dy <= 3; ++dy) {
        for (int dx = -3; dx <= 3; ++dx) c.set(sx + dx, sy + dy, color);
      }
      if (i >= p.labels.size() || p.labels[i].empty()) continue;
      const int lw = text_width(p.labels[i], 1);
      int ly = sy - 3;
      for (bool moved = true; moved;) {
        moved = false;
        for (const auto& b : boxes) {
          if (sx + 6 < b[2] && b[0] < sx + 6 + lw && ly < b[3] && b[1] < ly + 8) {
            ly = b[3] + 1;
            moved = true;
          }
        }
      }
      text(c, sx + 6, ly, p.labels[i], 1, color);
      boxes.push_back({sx + 6, ly, sx + 6 + lw, ly + 8});
    }
    return;
  }
  const size_t window = std::max<size_t>(1, n / 40);
  for (size_t i = 1; i < n; ++i) {
    const double u0 = ax.unit(p.x[i - 1]), v0 = ay.unit(p.y[i - 1]), u1 = ax.unit(p.x[i]),
                 v1 = ay.unit(p.y[i]);
    if (std::isnan(u0) || std::isnan(v0) || std::isnan(u1) || std::isnan(v1)) continue;
    c.line(ax.pixel(u0), ay.pixel(v0), ax.pixel(u1), ay.pixel(v1), kRaw);
  }
  // The moving average of the drawable values (in axis units).
  double sum = 0;
  size_t count = 0;
  double prev_sx = 0, prev_sy = 0;
  bool have_prev = false;
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = ay.unit(p.y[i]);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isnan(v[i])) sum += v[i], ++count;
    if (i >= window && !std::isnan(v[i - window])) sum -= v[i - window], --count;
    const double u = ax.unit(p.x[i]);
    if (count == 0 || std::isnan(u)) continue;
    const double sx = ax.pixel(u), sy = ay.pixel(sum / count);
    if (have_prev) c.line(prev_sx, prev_sy, sx, sy, kSmooth);
    prev_sx = sx, prev_sy = sy, have_prev = true;
  }
}

}  // namespace

Image plot_image(const std::vector<PlotPanel>& panels, int columns, int panel_width,
                 int panel_height) {
  if (panel_width < 120 || panel_height < 90) {
    throw Error(
        fmt::format("plot_image: panels of {} x {} pixels are too small (120 x 90 at least)",
                    panel_width, panel_height));
  }
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  columns = std::clamp(columns, 1, n);
  const int rows = (n + columns - 1) / columns;
  Canvas c(columns * panel_width, rows * panel_height);
  for (size_t i = 0; i < panels.size(); ++i) {
    draw_panel(c, static_cast<int>(i % columns) * panel_width,
               static_cast<int>(i / columns) * panel_height, panel_width, panel_height, panels[i]);
  }
  return Image{c.w, c.h, std::move(c.rgb)};
}

void write_plot_png(const std::string& path, const std::vector<PlotPanel>& panels, int columns,
                    int panel_width, int panel_height) {
  // Written beside the target, then renamed over it: a reader never sees half a file, and an
  // interrupted write leaves the earlier plot.
  const std::string tmp = path + ".partial";
  write_png(plot_image(panels, columns, panel_width, panel_height), tmp);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(fmt::format("{}: cannot replace it: {}", path, ec.message()));
  }
}

}  // namespace hood_cloth
