#include "hood_cloth/mocap/bvh.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace hood_cloth {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;
// Deeper than any real skeleton; keeps a malformed file from exhausting the stack.
constexpr int kMaxDepth = 256;

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Whitespace-separated tokens with their line numbers; braces are tokens of their own even when
// written against a name.
class Lexer {
 public:
  struct Token {
    std::string_view text;  // empty at the end of the text
    int line = 0;
  };

  Lexer(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  // At the end of the text: an empty token on the line of the last token (where the file ends).
  Token next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return {{}, last_line_};
    last_line_ = line_;
    const size_t begin = pos_;
    if (pos_ < text_.size() && (text_[pos_] == '{' || text_[pos_] == '}')) {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '{' &&
             text_[pos_] != '}') {
        ++pos_;
      }
    }
    return {text_.substr(begin, pos_ - begin), line_};
  }

  // The rest of the current line (after the last token), and moves to the next line.
  std::string_view rest_of_line() {
    const size_t end = text_.find('\n', pos_);
    const std::string_view rest =
        text_.substr(pos_, end == std::string_view::npos ? std::string_view::npos : end - pos_);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    if (end != std::string_view::npos) ++line_;
    return rest;
  }

  bool at_end() const { return pos_ >= text_.size(); }
  int line() const { return line_; }

  [[noreturn]] void fail(int line, const std::string& reason) const {
    throw BvhError(fmt::format("{}:{}: {}", source_, line, reason));
  }

 private:
  std::string_view text_;
  const std::string& source_;
  size_t pos_ = 0;
  int line_ = 1;
  int last_line_ = 1;
};

// A finite double from the whole of `text` (an optional leading '+' is accepted), or false.
bool parse_double(std::string_view text, double& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

bool parse_count(std::string_view text, long& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && value >= 0;
}

bool channel_from_name(std::string_view name, BvhChannel& channel) {
  static const std::pair<std::string_view, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXposition}, {"Yposition", BvhChannel::kYposition},
      {"Zposition", BvhChannel::kZposition}, {"Xrotation", BvhChannel::kXrotation},
      {"Yrotation", BvhChannel::kYrotation}, {"Zrotation", BvhChannel::kZrotation}};
  for (const auto& [n, c] : kNames) {
    if (n == name) {
      channel = c;
      return true;
    }
  }
  return false;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& source) : lex_(text, source) {
    clip_.source = source;
  }

  BvhClip parse() {
    expect("HIERARCHY", "a BVH file starts with HIERARCHY");
    const Lexer::Token root = lex_.next();
    if (root.text != "ROOT") {
      lex_.fail(root.line, fmt::format("expected ROOT, found {}", describe(root)));
    }
    parse_joint(-1, root.line, 0);
    const Lexer::Token motion = lex_.next();
    if (motion.text == "ROOT") {
      lex_.fail(motion.line, "a second ROOT: only one skeleton per file is supported");
    }
    if (motion.text != "MOTION") {
      lex_.fail(motion.line,
                fmt::format("expected MOTION after the hierarchy, found {}", describe(motion)));
    }
    int channels = 0;
    for (BvhJoint& j : clip_.joints) {
      j.first_channel = channels;
      channels += static_cast<int>(j.channels.size());
    }
    if (channels == 0) lex_.fail(motion.line, "the hierarchy has no channels");
    parse_motion(channels);
    return std::move(clip_);
  }

 private:
  static std::string describe(const Lexer::Token& t) {
    return t.text.empty() ? std::string("the end of the file") : fmt::format("'{}'", t.text);
  }

  void expect(std::string_view word, const std::string& why) {
    const Lexer::Token t = lex_.next();
    if (t.text != word) {
      lex_.fail(t.line, fmt::format("expected {}, found {} ({})", word, describe(t), why));
    }
  }

  double number(const std::string& what) {
    const Lexer::Token t = lex_.next();
    double v = 0;
    if (!parse_double(t.text, v)) {
      lex_.fail(t.line, fmt::format("{}: expected a number, found {}", what, describe(t)));
    }
    if (!std::isfinite(v)) lex_.fail(t.line, fmt::format("{}: '{}' is not finite", what, t.text));
    return v;
  }

  int add_joint(std::string name, int parent, int line, bool end_site) {
    const auto [it, fresh] = names_.emplace(name, line);
    if (!fresh) {
      lex_.fail(line, fmt::format("joint name '{}' is already used at line {}", name, it->second));
    }
    BvhJoint j;
    j.name = std::move(name);
    j.parent = parent;
    j.line = line;
    j.end_site = end_site;
    clip_.joints.push_back(std::move(j));
    return static_cast<int>(clip_.joints.size()) - 1;
  }

  // ROOT/JOINT name { OFFSET x y z CHANNELS n names... (JOINT ... | End Site {...})* }
  void parse_joint(int parent, int keyword_line, int depth) {
    if (depth > kMaxDepth) {
      lex_.fail(keyword_line, fmt::format("the hierarchy is nested deeper than {}", kMaxDepth));
    }
    const Lexer::Token name = lex_.next();
    if (name.text.empty() || name.text == "{" || name.text == "}") {
      lex_.fail(name.line, fmt::format("expected a joint name, found {}", describe(name)));
    }
    const int index = add_joint(std::string(name.text), parent, keyword_line, false);
    const std::string joint = clip_.joints[static_cast<size_t>(index)].name;
    const Lexer::Token open = lex_.next();
    if (open.text != "{") {
      lex_.fail(open.line,
                fmt::format("expected '{{' after joint '{}', found {}", joint, describe(open)));
    }
    bool has_offset = false, has_channels = false;
    while (true) {
      const Lexer::Token t = lex_.next();
      if (t.text.empty()) {
        lex_.fail(t.line, fmt::format("the file ends inside joint '{}' (opened at line {}): the "
                                      "hierarchy is truncated",
                                      joint, keyword_line));
      }
      if (t.text == "OFFSET") {
        if (has_offset) lex_.fail(t.line, fmt::format("joint '{}' has a second OFFSET", joint));
        has_offset = true;
        Vec3 offset;
        for (int k = 0; k < 3; ++k) offset[k] = number(fmt::format("OFFSET of joint '{}'", joint));
        clip_.joints[static_cast<size_t>(index)].offset = offset;
      } else if (t.text == "CHANNELS") {
        if (has_channels) lex_.fail(t.line, fmt::format("joint '{}' has a second CHANNELS", joint));
        has_channels = true;
        clip_.joints[static_cast<size_t>(index)].channels = channels(joint, t.line);
      } else if (t.text == "JOINT") {
        parse_joint(index, t.line, depth + 1);
      } else if (t.text == "End") {
        const Lexer::Token site = lex_.next();
        if (site.text != "Site") {
          lex_.fail(site.line,
                    fmt::format("expected 'Site' after 'End', found {}", describe(site)));
        }
        parse_end_site(index, joint, t.line);
      } else if (t.text == "}") {
        if (!has_offset) {
          lex_.fail(keyword_line, fmt::format("joint '{}' has no OFFSET", joint));
        }
        if (!has_channels) {
          lex_.fail(keyword_line, fmt::format("joint '{}' has no CHANNELS", joint));
        }
        return;
      } else {
        lex_.fail(t.line, fmt::format("unexpected '{}' in joint '{}' (expected OFFSET, CHANNELS, "
                                      "JOINT, End Site or '}}')",
                                      t.text, joint));
      }
    }
  }

  std::vector<BvhChannel> channels(const std::string& joint, int line) {
    const Lexer::Token count_token = lex_.next();
    long count = 0;
    if (!parse_count(count_token.text, count) || count > 6) {
      lex_.fail(count_token.line,
                fmt::format("CHANNELS of joint '{}': expected a channel count 0 to 6, found {}",
                            joint, describe(count_token)));
    }
    std::vector<BvhChannel> out;
    for (long k = 0; k < count; ++k) {
      const Lexer::Token t = lex_.next();
      BvhChannel c{};
      if (!channel_from_name(t.text, c)) {
        if (t.text.empty() || t.text == "JOINT" || t.text == "End" || t.text == "}" ||
            t.text == "OFFSET" || t.text == "CHANNELS") {
          lex_.fail(t.line, fmt::format("CHANNELS of joint '{}' (line {}) says {} but lists {}",
                                        joint, line, count, k));
        }
        lex_.fail(t.line, fmt::format("CHANNELS of joint '{}': unknown channel '{}' (expected "
                                      "X/Y/Z position or rotation, e.g. Zrotation)",
                                      joint, t.text));
      }
      for (const BvhChannel seen : out) {
        if (seen == c) {
          lex_.fail(t.line, fmt::format("CHANNELS of joint '{}': {} listed twice", joint, t.text));
        }
      }
      out.push_back(c);
    }
    return out;
  }

  void parse_end_site(int parent, const std::string& joint, int line) {
    const int index = add_joint(joint + "_End", parent, line, true);
    const Lexer::Token open = lex_.next();
    if (open.text != "{") {
      lex_.fail(open.line, fmt::format("expected '{{' after End Site of joint '{}', found {}",
                                       joint, describe(open)));
    }
    expect("OFFSET", fmt::format("an End Site (of joint '{}') holds one OFFSET", joint));
    Vec3 offset;
    for (int k = 0; k < 3; ++k)
      offset[k] = number(fmt::format("OFFSET of End Site of '{}'", joint));
    clip_.joints[static_cast<size_t>(index)].offset = offset;
    const Lexer::Token close = lex_.next();
    if (close.text != "}") {
      lex_.fail(close.line, fmt::format("expected '}}' closing the End Site of joint '{}' (line "
                                        "{}), found {}",
                                        joint, line, describe(close)));
    }
  }

  void parse_motion(int channels) {
    const Lexer::Token frames_word = lex_.next();
    if (frames_word.text != "Frames:") {
      lex_.fail(frames_word.line,
                fmt::format("expected 'Frames:' after MOTION, found {}", describe(frames_word)));
    }
    const Lexer::Token frames_token = lex_.next();
    long frames = 0;
    if (!parse_count(frames_token.text, frames) || frames > 100'000'000) {
      lex_.fail(frames_token.line,
                fmt::format("Frames: expected a frame count, found {}", describe(frames_token)));
    }
    const int frames_line = frames_word.line;
    expect("Frame", "the frame count is followed by 'Frame Time:'");
    expect("Time:", "the frame count is followed by 'Frame Time:'");
    const int time_line = lex_.line();
    clip_.frame_time = number("Frame Time");
    if (!(clip_.frame_time > 0)) {
      lex_.fail(time_line, fmt::format("Frame Time must be > 0 s, got {}", clip_.frame_time));
    }
    const std::string_view after = lex_.rest_of_line();
    for (const char c : after) {
      if (!is_space(c)) lex_.fail(time_line, "unexpected text after the frame time");
    }
    clip_.values.resize(frames, channels);
    long frame = 0;
    int last_line = time_line;  // of the last frame read, for the error on missing frames
    while (!lex_.at_end()) {
      const int line = lex_.line();
      const std::string_view text = lex_.rest_of_line();
      int count = 0;
      size_t pos = 0;
      while (true) {
        while (pos < text.size() && is_space(text[pos])) ++pos;
        if (pos >= text.size()) break;
        size_t end = pos;
        while (end < text.size() && !is_space(text[end])) ++end;
        const std::string_view token = text.substr(pos, end - pos);
        pos = end;
        if (frame >= frames) {
          lex_.fail(line, fmt::format("more frame lines than 'Frames: {}' (line {}) declares",
                                      frames, frames_line));
        }
        double v = 0;
        if (!parse_double(token, v)) {
          lex_.fail(line, fmt::format("frame {}, value {}: '{}' is not a number", frame, count + 1,
                                      token));
        }
        if (!std::isfinite(v)) {
          lex_.fail(line,
                    fmt::format("frame {}, value {}: '{}' is not finite", frame, count + 1, token));
        }
        if (count < channels) clip_.values(frame, count) = v;
        ++count;
      }
      if (count == 0) continue;  // blank lines (e.g. at the end) carry no frame
      if (count != channels) {
        lex_.fail(line, fmt::format("frame {} has {} values, expected {} (one per channel)", frame,
                                    count, channels));
      }
      last_line = line;
      ++frame;
    }
    if (frame != frames) {
      lex_.fail(last_line, fmt::format("the file ends after {} frame lines, but 'Frames: {}' "
                                       "(line {}) declares {}",
                                       frame, frames, frames_line, frames));
    }
  }

  Lexer lex_;
  BvhClip clip_;
  std::unordered_map<std::string, int> names_;  // joint name -> line
};

}  // namespace

const char* bvh_channel_name(BvhChannel channel) {
  switch (channel) {
    case BvhChannel::kXposition:
      return "Xposition";
    case BvhChannel::kYposition:
      return "Yposition";
    case BvhChannel::kZposition:
      return "Zposition";
    case BvhChannel::kXrotation:
      return "Xrotation";
    case BvhChannel::kYrotation:
      return "Yrotation";
    case BvhChannel::kZrotation:
      return "Zrotation";
  }
  return "unknown";
}

int BvhClip::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Isometry BvhClip::local_transform(int joint, int frame) const {
  if (joint < 0 || joint >= static_cast<int>(joints.size())) {
    throw BvhError(
        fmt::format("{}: joint index {} out of range ({} joints)", source, joint, joints.size()));
  }
  if (frame < -1 || frame >= num_frames()) {
    throw BvhError(
        fmt::format("{}: frame {} out of range ({} frames)", source, frame, num_frames()));
  }
  const BvhJoint& j = joints[static_cast<size_t>(joint)];
  Isometry t = Isometry::Identity();
  Vec3 translation = j.offset;
  if (frame >= 0) {
    Mat3 rotation = Mat3::Identity();
    for (size_t k = 0; k < j.channels.size(); ++k) {
      const double v = values(frame, j.first_channel + static_cast<Eigen::Index>(k));
      switch (j.channels[k]) {
        case BvhChannel::kXposition:
          translation.x() += v;
          break;
        case BvhChannel::kYposition:
          translation.y() += v;
          break;
        case BvhChannel::kZposition:
          translation.z() += v;
          break;
        case BvhChannel::kXrotation:
          rotation = rotation * Eigen::AngleAxisd(v * kDegree, Vec3::UnitX());
          break;
        case BvhChannel::kYrotation:
          rotation = rotation * Eigen::AngleAxisd(v * kDegree, Vec3::UnitY());
          break;
        case BvhChannel::kZrotation:
          rotation = rotation * Eigen::AngleAxisd(v * kDegree, Vec3::UnitZ());
          break;
      }
    }
    t.linear() = rotation;
  }
  t.translation() = translation;
  return t;
}

void BvhClip::world_transforms(int frame, std::vector<Isometry>& out) const {
  if (out.size() != joints.size()) out.resize(joints.size());
  for (size_t i = 0; i < joints.size(); ++i) {
    const Isometry local = local_transform(static_cast<int>(i), frame);
    const int parent = joints[i].parent;
    out[i] = parent < 0 ? local : out[static_cast<size_t>(parent)] * local;
  }
}

BvhClip read_bvh(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BvhError(fmt::format("{}: cannot open the BVH file", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw BvhError(fmt::format("{}: cannot read the BVH file", path));
  return parse_bvh(text.str(), path);
}

BvhClip parse_bvh(std::string_view text, const std::string& source) {
  return Parser(text, source).parse();
}

}  // namespace hood_cloth
