// read_obj(): the OBJ reader of load_mesh().
#include "read_obj.h"

#include <fmt/format.h>

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace detail {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits `line` at blanks into `words` (views into `line`).
void split_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
}

// The logical lines of an OBJ file: physical lines joined where one ends in a backslash, comments
// cut off. Numbered by their first physical line (from 1).
class Lines {
 public:
  Lines(const char* data, size_t size) : data_(data), size_(size) {}

  // The next logical line, false at the end of the file.
  bool next(std::string_view& line, std::int64_t& number) {
    if (pos_ >= size_) return false;
    number = physical_ + 1;
    joined_.clear();
    bool continued = false;
    std::string_view piece;
    do {
      const char* end = static_cast<const char*>(std::memchr(data_ + pos_, '\n', size_ - pos_));
      const size_t stop = end != nullptr ? static_cast<size_t>(end - data_) : size_;
      piece = std::string_view(data_ + pos_, stop - pos_);
      pos_ = stop + 1;
      ++physical_;
      const size_t hash = piece.find('#');
      if (hash != std::string_view::npos) piece = piece.substr(0, hash);
      size_t last = piece.size();
      while (last > 0 && is_blank(piece[last - 1])) --last;
      continued = hash == std::string_view::npos && last > 0 && piece[last - 1] == '\\';
      if (continued) piece = piece.substr(0, last - 1);
      if (continued || !joined_.empty()) {
        joined_.append(piece);
        joined_.push_back(' ');
      }
    } while (continued && pos_ < size_);
    line = joined_.empty() ? piece : std::string_view(joined_);
    return true;
  }

 private:
  const char* data_;
  size_t size_;
  size_t pos_ = 0;
  std::int64_t physical_ = 0;
  std::string joined_;
};

// Parses the whole of `word` as a double ('+' allowed in front). from_chars takes "inf" and
// "nan"; beyond double's range a number is an infinity (or, below it, zero or subnormal), as
// strtod makes it: validate_mesh() reports non-finite coordinates with the vertex.
bool parse_number(std::string_view word, double& value) {
  if (word.size() > 1 && word[0] == '+' && word[1] != '-' && word[1] != '+') word.remove_prefix(1);
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (end != word.data() + word.size()) return false;
  if (ec == std::errc::result_out_of_range) {
    value = std::strtod(std::string(word).c_str(), nullptr);  // syntax checked by from_chars
    return true;
  }
  return ec == std::errc();
}

bool parse_integer(std::string_view word, std::int64_t& value) {
  if (word.size() > 1 && word[0] == '+' && word[1] != '-' && word[1] != '+') word.remove_prefix(1);
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
  return ec == std::errc() && end == word.data() + word.size();
}

// A corner of a face statement until every vertex is read: its index as written (1-based, or
// negative from the vertices read so far, already resolved here to 0-based) and its line.
struct PendingCorner {
  std::int64_t index;  // 0-based once resolved; may be >= the final count (checked at the end)
  std::int64_t line;
};

}  // namespace

bool is_obj_extension(const std::string& extension) { return iequals(extension, "obj"); }

bool looks_like_obj(const char* data, size_t size) {
  static constexpr std::string_view kStatements[] = {"v", "vt", "vn", "vp", "f",      "l",
                                                     "p", "o",  "g",  "s",  "mtllib", "usemtl"};
  Lines lines(data, size);
  std::string_view line;
  std::int64_t number = 0;
  std::vector<std::string_view> words;
  while (lines.next(line, number)) {
    if (line.find('\0') != std::string_view::npos) return false;
    split_words(line, words);
    if (words.empty()) continue;
    for (const std::string_view s : kStatements) {
      if (words[0] == s) return true;
    }
    return false;
  }
  return false;
}

FileTriangles read_obj(const char* data, size_t size, const std::string& name) {
  const auto fail_at = [&](std::int64_t line, const std::string& why) {
    throw MeshError(fmt::format("{}: malformed OBJ, line {}: {}", name, line, why));
  };
  const void* nul = std::memchr(data, '\0', size);
  if (nul != nullptr) {
    const size_t offset = static_cast<size_t>(static_cast<const char*>(nul) - data);
    throw MeshError(fmt::format("{}: cannot parse: not an OBJ text file (a NUL byte at offset {})",
                                name, offset));
  }

  FileTriangles out;
  std::vector<PendingCorner> corners;  // every face's corners, back to back
  std::vector<size_t> face_ends;       // where each face's corners end
  Lines lines(data, size);
  std::string_view line;
  std::int64_t number = 0;
  std::vector<std::string_view> words;
  while (lines.next(line, number)) {
    split_words(line, words);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "v") {
      const size_t n = words.size() - 1;
      if (n != 3 && n != 4 && n != 6 && n != 7) {
        fail_at(number, fmt::format("'v' takes 3 numbers (x y z), 4 (x y z w) or 6-7 (x y z and a "
                                    "colour), got {}",
                                    n));
      }
      double value[4] = {0, 0, 0, 1};
      for (size_t k = 0; k < n; ++k) {
        double x = 0;
        if (!parse_number(words[k + 1], x)) {
          fail_at(number, fmt::format("'{}' is not a number", words[k + 1]));
        }
        if (k < 4) value[k] = x;
      }
      if (n == 4 && value[3] == 0.0) fail_at(number, "the vertex weight w is 0");
      const double w = n == 4 ? value[3] : 1.0;
      if (out.vertices.size() >= static_cast<size_t>(std::numeric_limits<int>::max())) {
        fail_at(number, "more than 2^31 - 1 vertices");
      }
      out.vertices.emplace_back(value[0] / w, value[1] / w, value[2] / w);
      continue;
    }
    if (key != "f") continue;  // everything else is skipped (see read_obj.h)
    for (size_t k = 1; k < words.size(); ++k) {
      const std::string_view corner = words[k];
      const size_t slash = corner.find('/');
      const std::string_view vertex = corner.substr(0, slash);
      std::int64_t index = 0;
      if (!parse_integer(vertex, index)) {
        fail_at(number, fmt::format("corner '{}' does not start with a vertex index", corner));
      }
      if (slash != std::string_view::npos) {
        // vt and vn indices are not used, but a corner is well formed or an error.
        const std::string_view rest = corner.substr(slash + 1);
        const size_t second = rest.find('/');
        if (second != std::string_view::npos &&
            rest.find('/', second + 1) != std::string_view::npos) {
          fail_at(number, fmt::format("corner '{}' has more than three fields", corner));
        }
        for (const std::string_view field :
             {rest.substr(0, second),
              second == std::string_view::npos ? std::string_view() : rest.substr(second + 1)}) {
          std::int64_t unused = 0;
          if (!field.empty() && !parse_integer(field, unused)) {
            fail_at(number, fmt::format("corner '{}': '{}' is not an index", corner, field));
          }
        }
      }
      const auto count = static_cast<std::int64_t>(out.vertices.size());
      if (index == 0) fail_at(number, fmt::format("corner '{}': OBJ indices start at 1", corner));
      if (index < 0) {
        if (index < -count) {
          fail_at(number, fmt::format("corner '{}' counts back past the first vertex ({} read "
                                      "so far)",
                                      corner, count));
        }
        index += count;
      } else {
        index -= 1;
      }
      corners.push_back({index, number});
    }
    face_ends.push_back(corners.size());
  }

  const auto count = static_cast<std::int64_t>(out.vertices.size());
  std::vector<int> polygon;
  size_t begin = 0;
  for (const size_t end : face_ends) {
    polygon.clear();
    for (size_t c = begin; c < end; ++c) {
      if (corners[c].index >= count) {
        fail_at(corners[c].line, fmt::format("vertex index {} is out of range: the file has {} "
                                             "vertices",
                                             corners[c].index + 1, count));
      }
      polygon.push_back(static_cast<int>(corners[c].index));
    }
    triangulate(polygon, out.vertices, out.triangles);
    begin = end;
  }
  keep_used_vertices(out);
  return out;
}

}  // namespace detail
}  // namespace hood_cloth
