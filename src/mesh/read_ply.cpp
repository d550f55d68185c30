// read_ply(): the PLY reader of load_mesh().
#include "read_ply.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>

#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace detail {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& reason) {
  throw MeshError(fmt::format("{}: {}", name, reason));
}

struct ScalarType {
  int bytes = 0;
  bool integer = false;
  bool is_signed = false;
};

bool scalar_type(const std::string& word, ScalarType& type) {
  static const std::map<std::string, ScalarType> kTypes = {
      {"char", {1, true, true}},    {"int8", {1, true, true}},     {"uchar", {1, true, false}},
      {"uint8", {1, true, false}},  {"short", {2, true, true}},    {"int16", {2, true, true}},
      {"ushort", {2, true, false}}, {"uint16", {2, true, false}},  {"int", {4, true, true}},
      {"int32", {4, true, true}},   {"uint", {4, true, false}},    {"uint32", {4, true, false}},
      {"float", {4, false, true}},  {"float32", {4, false, true}}, {"double", {8, false, true}},
      {"float64", {8, false, true}}};
  const auto it = kTypes.find(word);
  if (it == kTypes.end()) return false;
  type = it->second;
  return true;
}

// What a property is to the reader.
enum class Role { kOther, kX, kY, kZ, kVertexIndices };

struct Property {
  std::string name;
  ScalarType type;  // a list's items
  bool list = false;
  ScalarType length_type;  // a list's length
  Role role = Role::kOther;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  bool vertex = false;  // the "vertex" element
  bool face = false;    // the "face" element
};

enum class Encoding { kAscii, kLittleEndian, kBigEndian };

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  std::uint64_t num_vertices = 0;
  size_t body = 0;    // offset of the first byte after the header
  int body_line = 0;  // line number of the body's first line
};

// The header of the PLY file of `size` bytes at `data`, which starts at its magic number. Line
// numbers count from the magic number's line.
Header read_header(const char* data, size_t size, const std::string& name) {
  Header header;
  size_t pos = 0;
  int line_number = 0;
  bool format = false;
  const auto bad = [&](const std::string& why) {
    fail(name, fmt::format("malformed PLY header, line {}: {}", line_number, why));
  };
  while (true) {
    if (pos >= size) {
      fail(name, fmt::format("malformed PLY header: no end_header in the {} bytes", size));
    }
    const char* end = static_cast<const char*>(std::memchr(data + pos, '\n', size - pos));
    const size_t stop = end != nullptr ? static_cast<size_t>(end - data) : size;
    std::istringstream line(std::string(data + pos, stop - pos));
    pos = stop + 1;
    ++line_number;
    std::vector<std::string> words;
    for (std::string w; line >> w;) words.push_back(w);
    if (line_number == 1) {
      if (words.size() != 1 || !iequals(words[0], "ply")) bad("the first line must be 'ply'");
      continue;
    }
    if (words.empty()) continue;
    const std::string& key = words[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") break;
    if (key == "format") {
      if (words.size() != 3 || (words[1] != "ascii" && words[1] != "binary_little_endian" &&
                                words[1] != "binary_big_endian")) {
        bad("expected 'format ascii|binary_little_endian|binary_big_endian VERSION'");
      }
      header.encoding = words[1] == "ascii"                  ? Encoding::kAscii
                        : words[1] == "binary_little_endian" ? Encoding::kLittleEndian
                                                             : Encoding::kBigEndian;
      format = true;
    } else if (key == "element") {
      if (words.size() != 3 || words[2].empty() || words[2].size() > 18 ||
          !std::all_of(words[2].begin(), words[2].end(),
                       [](char c) { return c >= '0' && c <= '9'; })) {
        bad("expected 'element NAME COUNT'");
      }
      Element e;
      e.name = words[1];
      e.count = std::stoull(words[2]);
      e.vertex = iequals(e.name, "vertex");
      e.face = iequals(e.name, "face");
      for (const Element& other : header.elements) {
        if ((e.vertex && other.vertex) || (e.face && other.face)) {
          bad(fmt::format("a second '{}' element", e.name));
        }
      }
      if (iequals(e.name, "tristrips") && e.count > 0) {
        bad("'tristrips' elements are not read: export the mesh with a 'face' element");
      }
      header.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (header.elements.empty()) bad("a property before any element");
      Element& e = header.elements.back();
      Property p;
      p.list = words.size() == 5 && words[1] == "list";
      const bool typed = p.list
                             ? scalar_type(words[2], p.length_type) && scalar_type(words[3], p.type)
                             : words.size() == 3 && scalar_type(words[1], p.type);
      if (!typed) bad("expected 'property TYPE NAME' or 'property list TYPE TYPE NAME'");
      if (p.list && !p.length_type.integer) bad("a list's length type must be an integer type");
      p.name = words.back();
      if (e.vertex && !p.list) {
        p.role = iequals(p.name, "x")   ? Role::kX
                 : iequals(p.name, "y") ? Role::kY
                 : iequals(p.name, "z") ? Role::kZ
                                        : Role::kOther;
      }
      if (e.face && (iequals(p.name, "vertex_indices") || iequals(p.name, "vertex_index"))) {
        if (!p.list || !p.type.integer) {
          bad(fmt::format("the face property '{}' must be a list of integers", p.name));
        }
        p.role = Role::kVertexIndices;
      }
      for (const Property& other : e.properties) {
        if (other.name == p.name) bad(fmt::format("a second property '{}'", p.name));
        if (p.role == Role::kVertexIndices && other.role == p.role) {
          bad("a second list of vertex indices");
        }
      }
      e.properties.push_back(std::move(p));
    } else {
      bad(fmt::format("unknown keyword '{}'", key));
    }
  }
  if (!format) fail(name, "malformed PLY header: no format line");
  header.body = std::min(pos, size);
  header.body_line = line_number + 1;

  const Element* vertex = nullptr;
  for (const Element& e : header.elements) {
    if (e.vertex) vertex = &e;
  }
  if (vertex == nullptr) fail(name, "malformed PLY header: no 'vertex' element");
  const std::pair<Role, const char*> kAxes[] = {{Role::kX, "x"}, {Role::kY, "y"}, {Role::kZ, "z"}};
  for (const auto& [role, axis] : kAxes) {
    if (std::none_of(vertex->properties.begin(), vertex->properties.end(),
                     [role = role](const Property& p) { return p.role == role; })) {
      fail(name,
           fmt::format("malformed PLY header: the vertex element has no property '{}'", axis));
    }
  }
  // Every property takes at least one byte: counts the body cannot hold are lies, caught here
  // before anything is reserved for them.
  const std::uint64_t body = size - header.body;
  for (const Element& e : header.elements) {
    if (!e.properties.empty() && e.count > body / e.properties.size()) {
      fail(name, fmt::format("the PLY header declares {} '{}' elements of {} properties, more "
                             "than the {} bytes after it can hold",
                             e.count, e.name, e.properties.size(), body));
    }
  }
  if (vertex->count > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
    fail(name, fmt::format("the PLY header declares {} vertices, more than {}", vertex->count,
                           std::numeric_limits<int>::max()));
  }
  header.num_vertices = vertex->count;
  return header;
}

// The body of an ASCII PLY file: whitespace-separated values.
class AsciiBody {
 public:
  AsciiBody(const char* data, size_t size, const Header& header, const std::string& name)
      : data_(data), size_(size), pos_(header.body), line_(header.body_line), name_(name) {}

  double scalar(const ScalarType& /*type*/, const Element& e, std::uint64_t i) {
    const std::string_view token = next(e, i);
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc::result_out_of_range && end == digits.data() + digits.size()) {
      // A decimal beyond double's range: its infinity (or 0), which validation reports.
      return std::strtod(std::string(token).c_str(), nullptr);
    }
    if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
      fail(e, i, fmt::format("'{}' is not a number", shown(token)));
    }
    return value;
  }

  // A list's length: a non-negative integer, no more than the bytes left can hold.
  std::uint64_t length(const Property& p, const Element& e, std::uint64_t i) {
    const std::string_view token = next(e, i);
    std::int64_t n = 0;
    if (!integer(token, n) || n < 0) {
      fail(e, i,
           fmt::format("the length of list '{}' is not a non-negative integer: '{}'", p.name,
                       shown(token)));
    }
    if (static_cast<std::uint64_t>(n) > size_ - pos_) {
      fail(e, i, fmt::format("list '{}' declares {} values, more than the file holds", p.name, n));
    }
    return static_cast<std::uint64_t>(n);
  }

  std::int64_t index(const ScalarType& /*type*/, const Element& e, std::uint64_t i) {
    const std::string_view token = next(e, i);
    std::int64_t v = 0;
    if (!integer(token, v)) {
      fail(e, i, fmt::format("vertex index '{}' is not an integer", shown(token)));
    }
    return v;
  }

  [[noreturn]] void fail(const Element& e, std::uint64_t i, const std::string& why) const {
    detail::fail(name_, fmt::format("malformed PLY body, line {} ('{}' element {}): {}", line_,
                                    e.name, i, why));
  }

 private:
  static bool space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }

  static bool integer(std::string_view token, std::int64_t& value) {
    if (!token.empty() && token[0] == '+') token.remove_prefix(1);
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    return !token.empty() && ec == std::errc() && end == token.data() + token.size();
  }

  // A token as an error message shows it: at most 24 bytes, non-printing bytes escaped.
  static std::string shown(std::string_view token) {
    std::string out;
    for (size_t k = 0; k < token.size() && k < 24; ++k) {
      const auto c = static_cast<unsigned char>(token[k]);
      out += std::isprint(c) ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
    }
    return token.size() > 24 ? out + "..." : out;
  }

  std::string_view next(const Element& e, std::uint64_t i) {
    while (pos_ < size_ && space(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= size_) {
      detail::fail(name_, fmt::format("malformed PLY body: the file ends in '{}' element {} of {}",
                                      e.name, i, e.count));
    }
    const size_t start = pos_;
    while (pos_ < size_ && !space(data_[pos_])) ++pos_;
    return {data_ + start, pos_ - start};
  }

  const char* data_;
  size_t size_;
  size_t pos_;
  int line_;
  const std::string& name_;
};

// The body of a binary PLY file: values of the declared types, back to back.
class BinaryBody {
 public:
  BinaryBody(const char* data, size_t size, const Header& header, const std::string& name)
      : data_(data),
        size_(size),
        pos_(header.body),
        big_endian_(header.encoding == Encoding::kBigEndian),
        name_(name) {}

  double scalar(const ScalarType& type, const Element& e, std::uint64_t i) {
    const std::uint64_t bits = read(type, e, i);
    if (type.integer) return static_cast<double>(as_integer(type, bits));
    if (type.bytes == 4) {
      const auto narrow = static_cast<std::uint32_t>(bits);
      float value;
      std::memcpy(&value, &narrow, sizeof value);
      return value;
    }
    double value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }

  std::uint64_t length(const Property& p, const Element& e, std::uint64_t i) {
    const std::int64_t n = as_integer(p.length_type, read(p.length_type, e, i));
    if (n < 0) fail(e, i, fmt::format("list '{}' has a negative length {}", p.name, n));
    if (static_cast<std::uint64_t>(n) > (size_ - pos_) / static_cast<std::uint64_t>(p.type.bytes)) {
      fail(e, i, fmt::format("list '{}' of {} values runs past the end of the file", p.name, n));
    }
    return static_cast<std::uint64_t>(n);
  }

  std::int64_t index(const ScalarType& type, const Element& e, std::uint64_t i) {
    return as_integer(type, read(type, e, i));
  }

  [[noreturn]] void fail(const Element& e, std::uint64_t i, const std::string& why) const {
    detail::fail(name_, fmt::format("malformed PLY body, byte {} ('{}' element {}): {}", pos_,
                                    e.name, i, why));
  }

 private:
  // The next value's bytes, as an unsigned integer in the host's order.
  std::uint64_t read(const ScalarType& type, const Element& e, std::uint64_t i) {
    const auto bytes = static_cast<size_t>(type.bytes);
    if (size_ - pos_ < bytes) {
      detail::fail(name_, fmt::format("malformed PLY body: the file ends in '{}' element {} of {}",
                                      e.name, i, e.count));
    }
    std::uint64_t bits = 0;
    for (size_t k = 0; k < bytes; ++k) {
      const auto byte = static_cast<std::uint64_t>(
          static_cast<unsigned char>(data_[pos_ + (big_endian_ ? bytes - 1 - k : k)]));
      bits |= byte << (8 * k);
    }
    pos_ += bytes;
    return bits;
  }

  static std::int64_t as_integer(const ScalarType& type, std::uint64_t bits) {
    if (type.is_signed && type.bytes < 8 && (bits >> (8 * type.bytes - 1)) != 0) {
      bits |= ~std::uint64_t{0} << (8 * type.bytes);  // sign extension
    }
    return static_cast<std::int64_t>(bits);
  }

  const char* data_;
  size_t size_;
  size_t pos_;
  bool big_endian_;
  const std::string& name_;
};

template <class Body>
FileTriangles read_body(const Header& header, Body& body) {
  FileTriangles out;
  std::vector<int> polygon_corners;  // every face's corners, back to back
  std::vector<size_t> polygon_ends;  // where each face's corners end
  for (const Element& e : header.elements) {
    if (e.properties.empty()) continue;  // nothing to read, whatever the count
    if (e.vertex) out.vertices.reserve(e.count);
    if (e.face) polygon_ends.reserve(e.count);
    for (std::uint64_t i = 0; i < e.count; ++i) {
      Vec3 position = Vec3::Zero();
      for (const Property& p : e.properties) {
        if (!p.list) {
          const double value = body.scalar(p.type, e, i);
          if (p.role == Role::kX) position.x() = value;
          if (p.role == Role::kY) position.y() = value;
          if (p.role == Role::kZ) position.z() = value;
          continue;
        }
        const std::uint64_t n = body.length(p, e, i);
        for (std::uint64_t k = 0; k < n; ++k) {
          if (p.role != Role::kVertexIndices) {
            body.scalar(p.type, e, i);
            continue;
          }
          const std::int64_t v = body.index(p.type, e, i);
          if (v < 0 || static_cast<std::uint64_t>(v) >= header.num_vertices) {
            body.fail(e, i,
                      fmt::format("corner {} is vertex {}, out of range [0, {})", k, v,
                                  header.num_vertices));
          }
          polygon_corners.push_back(static_cast<int>(v));
        }
        if (p.role == Role::kVertexIndices) polygon_ends.push_back(polygon_corners.size());
      }
      if (e.vertex) out.vertices.push_back(position);
    }
  }
  std::vector<int> corners;
  size_t begin = 0;
  for (const size_t end : polygon_ends) {
    corners.assign(polygon_corners.begin() + static_cast<std::ptrdiff_t>(begin),
                   polygon_corners.begin() + static_cast<std::ptrdiff_t>(end));
    triangulate(corners, out.vertices, out.triangles);
    begin = end;
  }
  keep_used_vertices(out);  // as for the other formats, in file order
  return out;
}

}  // namespace

bool is_ply_extension(const std::string& extension) { return iequals(extension, "ply"); }

namespace {
// The bytes ply_magic_offset() skips before the magic number.
bool is_ply_leading_blank(char c) {
  return c == '\n' || c == '\r' || c == '\f' || c == '\0' || c == ' ' || c == '\t' || c == '\v';
}
}  // namespace

size_t ply_magic_offset(const char* data, size_t size) {
  size_t i = 0;
  while (i < size && is_ply_leading_blank(data[i])) ++i;
  return size - i >= 3 && iequals(std::string_view(data + i, 3), "ply") ? i : std::string::npos;
}

FileTriangles read_ply(const char* data, size_t size, const std::string& name) {
  const size_t magic = ply_magic_offset(data, size);
  if (magic == std::string::npos) {
    fail(name, "cannot parse: not a PLY file (it does not start with 'ply')");
  }
  data += magic;
  size -= magic;
  const Header header = read_header(data, size, name);
  if (header.encoding == Encoding::kAscii) {
    AsciiBody body(data, size, header, name);
    return read_body(header, body);
  }
  BinaryBody body(data, size, header, name);
  return read_body(header, body);
}

}  // namespace detail
}  // namespace hood_cloth
