#include "hood_cloth/train/png_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>

#include "hood_cloth/core/types.h"
#include "hood_cloth/model/safetensors.h"

namespace hood_cloth {
namespace {

// ---- PNG container ----

std::uint32_t crc32(const std::string& bytes, size_t begin) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xffffffffu;
  for (size_t i = begin; i < bytes.size(); ++i) {
    c = table[(c ^ static_cast<std::uint8_t>(bytes[i])) & 0xff] ^ (c >> 8);
  }
  return c ^ 0xffffffffu;
}

void put_be32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xff));
}

void chunk(std::string& out, const char* type, const std::string& data) {
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const size_t start = out.size();
  out += type;
  out += data;
  put_be32(out, crc32(out, start));
}

// ---- deflate: fixed Huffman codes, matches at distance 3 (the pixel to the left) and one row
// up, which is where plot images repeat themselves ----

class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void bits(std::uint32_t value, int count) {  // LSB first
    buffer_ |= value << used_;
    used_ += count;
    while (used_ >= 8) {
      out_.push_back(static_cast<char>(buffer_ & 0xff));
      buffer_ >>= 8;
      used_ -= 8;
    }
  }
  void code(std::uint32_t value, int length) {  // Huffman codes go MSB first
    std::uint32_t r = 0;
    for (int i = 0; i < length; ++i) r |= ((value >> i) & 1u) << (length - 1 - i);
    bits(r, length);
  }
  void flush() {
    if (used_ > 0) out_.push_back(static_cast<char>(buffer_ & 0xff));
    buffer_ = 0;
    used_ = 0;
  }

 private:
  std::string& out_;
  std::uint32_t buffer_ = 0;
  int used_ = 0;
};

void literal(BitWriter& w, int v) {
  if (v <= 143) {
    w.code(0x30 + v, 8);
  } else if (v <= 255) {
    w.code(0x190 + (v - 144), 9);
  } else if (v <= 279) {
    w.code(v - 256, 7);
  } else {
    w.code(0xc0 + (v - 280), 8);
  }
}

void match(BitWriter& w, int length, int distance) {
  static const int kLenBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                   31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static const int kLenExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                    2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  static const int kDistBase[30] = {1,    2,    3,    4,    5,    7,    9,    13,    17,    25,
                                    33,   49,   65,   97,   129,  193,  257,  385,   513,   769,
                                    1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
  static const int kDistExtra[30] = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                     6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
  int l = 28;
  while (kLenBase[l] > length) --l;
  literal(w, 257 + l);
  w.bits(static_cast<std::uint32_t>(length - kLenBase[l]), kLenExtra[l]);
  int d = 29;
  while (kDistBase[d] > distance) --d;
  w.code(static_cast<std::uint32_t>(d), 5);
  w.bits(static_cast<std::uint32_t>(distance - kDistBase[d]), kDistExtra[d]);
}

std::string zlib_compress(const std::string& data, int row_stride) {
  std::string out;
  out.push_back(0x78);
  out.push_back(0x01);
  BitWriter w(out);
  w.bits(1, 1);  // final block
  w.bits(1, 2);  // fixed Huffman codes
  const int n = static_cast<int>(data.size());
  const int distances[2] = {3, row_stride};
  int i = 0;
  while (i < n) {
    int best_len = 0, best_d = 0;
    for (int d : distances) {
      if (d > i || d > 32768) continue;
      int len = 0;
      while (len < 258 && i + len < n && data[i + len] == data[i + len - d]) ++len;
      if (len > best_len) best_len = len, best_d = d;
    }
    if (best_len >= 3) {
      match(w, best_len, best_d);
      i += best_len;
    } else {
      literal(w, static_cast<std::uint8_t>(data[i]));
      ++i;
    }
  }
  literal(w, 256);
  w.flush();
  std::uint32_t a = 1, b = 0;
  for (char c : data) {
    a = (a + static_cast<std::uint8_t>(c)) % 65521;
    b = (b + a) % 65521;
  }
  put_be32(out, (b << 16) | a);
  return out;
}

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

void draw_panel(Canvas& c, int ox, int oy, int pw, int ph, const PlotPanel& p) {
  constexpr std::array<std::uint8_t, 3> kAxis{60, 60, 60}, kGrid{225, 225, 225},
      kRaw{170, 195, 235}, kSmooth{20, 70, 170}, kText{30, 30, 30};
  const int left = ox + 78, right = ox + pw - 12, top = oy + 26, bottom = oy + ph - 26;
  text(c, ox + (pw - text_width(p.title, 2)) / 2, oy + 6, p.title, 2, kText);
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (size_t i = 0; i < p.x.size() && i < p.y.size(); ++i) {
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) continue;
    x0 = std::min(x0, p.x[i]);
    x1 = std::max(x1, p.x[i]);
    y0 = std::min(y0, p.y[i]);
    y1 = std::max(y1, p.y[i]);
  }
  c.line(left, top, left, bottom, kAxis);
  c.line(left, bottom, right, bottom, kAxis);
  if (!(x1 >= x0) || !(y1 >= y0)) {
    text(c, left + 10, (top + bottom) / 2, "no data", 1, kText);
    return;
  }
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) {
    const double pad = y0 == 0 ? 1 : std::abs(y0) * 0.1;
    y0 -= pad, y1 += pad;
  }
  const double ystep = nice_step(y1 - y0, 4), xstep = nice_step(x1 - x0, 4);
  y0 = std::floor(y0 / ystep) * ystep;
  y1 = std::ceil(y1 / ystep) * ystep;
  const auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (right - left); };
  const auto py = [&](double y) { return bottom - (y - y0) / (y1 - y0) * (bottom - top); };
  for (double y = y0; y <= y1 + 0.5 * ystep; y += ystep) {
    c.line(left + 1, py(y), right, py(y), kGrid);
    const std::string s = tick_label(y, ystep);
    text(c, left - 6 - text_width(s, 1), static_cast<int>(py(y)) - 3, s, 1, kText);
  }
  for (double x = std::ceil(x0 / xstep) * xstep; x <= x1; x += xstep) {
    c.line(px(x), bottom, px(x), bottom + 4, kAxis);
    const std::string s = tick_label(x, xstep);
    text(c, static_cast<int>(px(x)) - text_width(s, 1) / 2, bottom + 8, s, 1, kText);
  }
  const size_t n = std::min(p.x.size(), p.y.size());
  const size_t window = std::max<size_t>(1, n / 40);
  double sum = 0;
  size_t count = 0;
  double prev_sx = 0, prev_sy = 0;
  bool have_prev = false;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0 && std::isfinite(p.y[i]) && std::isfinite(p.y[i - 1])) {
      c.line(px(p.x[i - 1]), py(p.y[i - 1]), px(p.x[i]), py(p.y[i]), kRaw);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (std::isfinite(p.y[i])) sum += p.y[i], ++count;
    if (i >= window && std::isfinite(p.y[i - window])) sum -= p.y[i - window], --count;
    if (count == 0) continue;
    const double sx = px(p.x[i]), sy = py(sum / count);
    if (have_prev) c.line(prev_sx, prev_sy, sx, sy, kSmooth);
    prev_sx = sx, prev_sy = sy, have_prev = true;
  }
}

}  // namespace

std::string encode_png(int width, int height, const std::vector<std::uint8_t>& rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != 3 * static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw Error(
        fmt::format("encode_png: {} bytes for {} x {} RGB pixels", rgb.size(), width, height));
  }
  const int stride = 1 + 3 * width;
  std::string raw;
  raw.reserve(static_cast<size_t>(stride) * height);
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);  // filter: none
    raw.append(reinterpret_cast<const char*>(rgb.data()) + 3 * static_cast<size_t>(y) * width,
               3 * static_cast<size_t>(width));
  }
  std::string out = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put_be32(ihdr, static_cast<std::uint32_t>(width));
  put_be32(ihdr, static_cast<std::uint32_t>(height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, no filter, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", zlib_compress(raw, stride));
  chunk(out, "IEND", "");
  return out;
}

void write_plot_png(const std::string& path, const std::vector<PlotPanel>& panels, int columns,
                    int panel_width, int panel_height) {
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  columns = std::clamp(columns, 1, n);
  const int rows = (n + columns - 1) / columns;
  Canvas c(columns * panel_width, rows * panel_height);
  for (size_t i = 0; i < panels.size(); ++i) {
    draw_panel(c, static_cast<int>(i % columns) * panel_width,
               static_cast<int>(i / columns) * panel_height, panel_width, panel_height, panels[i]);
  }
  write_file_atomically(path, encode_png(c.w, c.h, c.rgb));
}

}  // namespace hood_cloth
