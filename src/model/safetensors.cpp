#include "hood_cloth/model/safetensors.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

namespace hood_cloth {

// The format is little-endian; tensors are copied as raw bytes, which is only right on a
// little-endian host (every platform hood_cloth targets).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "safetensors I/O assumes little-endian");

namespace {

using nlohmann::json;

constexpr const char* kMetadataKey = "__metadata__";

struct Entry {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<std::int64_t> shape;
  std::uint64_t begin = 0, end = 0;
};

bool parse_dtype(const std::string& s, DType* out) {
  static const std::pair<const char*, DType> kTypes[] = {{"F32", DType::kF32},
                                                         {"F64", DType::kF64},
                                                         {"I32", DType::kI32},
                                                         {"I64", DType::kI64},
                                                         {"U8", DType::kU8}};
  for (const auto& [text, type] : kTypes) {
    if (s == text) {
      *out = type;
      return true;
    }
  }
  return false;
}

// numel of `shape` or -1 on a negative extent or overflow past 2^62.
std::int64_t checked_numel(const std::vector<std::int64_t>& shape) {
  std::int64_t n = 1;
  for (std::int64_t d : shape) {
    if (d < 0) return -1;
    if (d != 0 && n > (std::int64_t{1} << 62) / d) return -1;
    n *= d;
  }
  return n;
}

// Bytes of `numel` elements of `dtype`, or -1 for a negative count or past 2^62 bytes (numel
// alone may reach 2^62: times 8 bytes that wraps around 2^64, to 0 for 2^61 elements).
std::int64_t checked_bytes(std::int64_t numel, DType dtype) {
  const std::int64_t size = dtype_size(dtype);
  if (numel < 0 || numel > (std::int64_t{1} << 62) / size) return -1;
  return numel * size;
}

std::uint64_t read_u64_le(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// `v` as JSON text for a message, at most a few elements of its top level deep: dump() recurses
// into nested arrays, and a header of deeply nested brackets overflowed the stack.
std::string brief(const json& v) {
  if (v.is_array()) {
    std::string out = "[";
    size_t i = 0;
    for (const json& e : v) {
      if (i == 8) {
        out += fmt::format(", ... ({} elements)", v.size());
        break;
      }
      out += (i++ == 0 ? "" : ", ") +
             (e.is_structured() ? std::string(e.is_array() ? "[...]" : "{...}") : e.dump());
    }
    return out + "]";
  }
  if (v.is_object()) return "{...}";
  std::string text = v.dump();
  return text.size() > 80 ? text.substr(0, 77) + "..." : text;
}

// Parses and validates the JSON header against a byte buffer of `data_size` bytes. Returns the
// entries sorted by offset.
std::vector<Entry> parse_header(const std::string& header, std::uint64_t data_size,
                                const std::string& name, TensorFile* out) {
  json j;
  try {
    j = json::parse(header);
  } catch (const json::exception& e) {
    throw SafetensorsError(
        fmt::format("safetensors '{}': the header is not valid JSON ({})", name, e.what()));
  }
  if (!j.is_object()) {
    throw SafetensorsError(fmt::format("safetensors '{}': the header is not a JSON object", name));
  }
  std::vector<Entry> entries;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const json& value = it.value();
    if (key == kMetadataKey) {
      if (!value.is_object()) {
        throw SafetensorsError(
            fmt::format("safetensors '{}': __metadata__ is not an object", name));
      }
      for (auto m = value.begin(); m != value.end(); ++m) {
        if (!m.value().is_string()) {
          throw SafetensorsError(fmt::format(
              "safetensors '{}': __metadata__ value '{}' is not a string", name, m.key()));
        }
        out->metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const auto bad = [&](const std::string& why) {
      return SafetensorsError(fmt::format("safetensors '{}': tensor '{}': {}", name, key, why));
    };
    if (!value.is_object() || !value.contains("dtype") || !value.contains("shape") ||
        !value.contains("data_offsets")) {
      throw bad("entry must be an object with dtype, shape and data_offsets");
    }
    Entry e;
    e.name = key;
    const json& dtype = value["dtype"];
    if (!dtype.is_string() || !parse_dtype(dtype.get<std::string>(), &e.dtype)) {
      throw bad(
          fmt::format("unsupported dtype {} (supported: F32, F64, I32, I64, U8)", brief(dtype)));
    }
    const json& shape = value["shape"];
    if (!shape.is_array()) throw bad("shape is not an array");
    for (const json& d : shape) {
      if (!d.is_number_integer() || d.get<std::int64_t>() < 0) {
        throw bad(
            fmt::format("shape {} has an extent that is not a non-negative integer", brief(shape)));
      }
      e.shape.push_back(d.get<std::int64_t>());
    }
    const std::int64_t needed = checked_bytes(checked_numel(e.shape), e.dtype);
    if (needed < 0) {
      throw bad(fmt::format("shape {} of {} overflows", brief(shape), dtype_name(e.dtype)));
    }
    const json& offsets = value["data_offsets"];
    if (!offsets.is_array() || offsets.size() != 2 || !offsets[0].is_number_unsigned() ||
        !offsets[1].is_number_unsigned()) {
      throw bad("data_offsets must be two non-negative integers");
    }
    e.begin = offsets[0].get<std::uint64_t>();
    e.end = offsets[1].get<std::uint64_t>();
    if (e.begin > e.end || e.end > data_size) {
      throw bad(fmt::format("data_offsets [{}, {}] lie outside the {} data bytes", e.begin, e.end,
                            data_size));
    }
    const auto expected = static_cast<std::uint64_t>(needed);
    if (e.end - e.begin != expected) {
      throw bad(fmt::format("data_offsets span {} bytes but shape {} of {} needs {}",
                            e.end - e.begin, brief(shape), dtype_name(e.dtype), expected));
    }
    entries.push_back(std::move(e));
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  // The format requires the buffer to be indexed entirely, without holes or overlaps.
  std::uint64_t cursor = 0;
  for (const Entry& e : entries) {
    if (e.begin != cursor) {
      throw SafetensorsError(fmt::format(
          "safetensors '{}': tensor '{}' starts at byte {} but the previous tensor ends at {} "
          "({})",
          name, e.name, e.begin, cursor, e.begin < cursor ? "overlap" : "hole"));
    }
    cursor = e.end;
  }
  if (cursor != data_size) {
    throw SafetensorsError(
        fmt::format("safetensors '{}': the tensors cover {} bytes but the file holds {} data bytes",
                    name, cursor, data_size));
  }
  return entries;
}

json entry_json(const Tensor& t, std::uint64_t begin) {
  return json{{"dtype", dtype_name(t.dtype)},
              {"shape", t.shape},
              {"data_offsets", {begin, begin + t.bytes.size()}}};
}

}  // namespace

const char* dtype_name(DType dtype) {
  switch (dtype) {
    case DType::kF32:
      return "F32";
    case DType::kF64:
      return "F64";
    case DType::kI32:
      return "I32";
    case DType::kI64:
      return "I64";
    case DType::kU8:
      return "U8";
  }
  return "?";
}

int dtype_size(DType dtype) {
  switch (dtype) {
    case DType::kF32:
      return 4;
    case DType::kF64:
      return 8;
    case DType::kI32:
      return 4;
    case DType::kI64:
      return 8;
    case DType::kU8:
      return 1;
  }
  return 1;
}

std::int64_t Tensor::numel() const { return checked_numel(shape); }

Tensor Tensor::from_f32(std::vector<std::int64_t> shape, const std::vector<float>& values) {
  Tensor t;
  t.dtype = DType::kF32;
  t.shape = std::move(shape);
  if (t.numel() != static_cast<std::int64_t>(values.size())) {
    throw SafetensorsError(fmt::format("Tensor::from_f32: {} values for a shape of {} elements",
                                       values.size(), t.numel()));
  }
  t.bytes.resize(values.size() * sizeof(float));
  if (!values.empty()) std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
  return t;
}

Tensor Tensor::from_f64(std::vector<std::int64_t> shape, const std::vector<double>& values) {
  Tensor t;
  t.dtype = DType::kF64;
  t.shape = std::move(shape);
  if (t.numel() != static_cast<std::int64_t>(values.size())) {
    throw SafetensorsError(fmt::format("Tensor::from_f64: {} values for a shape of {} elements",
                                       values.size(), t.numel()));
  }
  t.bytes.resize(values.size() * sizeof(double));
  if (!values.empty()) std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
  return t;
}

std::vector<float> Tensor::to_f32(const std::string& name) const {
  if (dtype != DType::kF32) {
    throw SafetensorsError(
        fmt::format("tensor '{}' has dtype {}, expected F32", name, dtype_name(dtype)));
  }
  std::vector<float> v(bytes.size() / sizeof(float));
  if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(float));
  return v;
}

std::vector<double> Tensor::to_f64(const std::string& name) const {
  if (dtype != DType::kF64) {
    throw SafetensorsError(
        fmt::format("tensor '{}' has dtype {}, expected F64", name, dtype_name(dtype)));
  }
  std::vector<double> v(bytes.size() / sizeof(double));
  if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(double));
  return v;
}

std::string serialize_safetensors(const TensorFile& file) {
  json header = json::object();
  if (!file.metadata.empty()) header[kMetadataKey] = file.metadata;
  std::uint64_t offset = 0;
  for (const auto& [name, t] : file.tensors) {
    if (name.empty() || name == kMetadataKey) {
      throw SafetensorsError(fmt::format("serialize_safetensors: invalid tensor name '{}'", name));
    }
    const std::int64_t needed = checked_bytes(t.numel(), t.dtype);
    if (needed < 0) {
      throw SafetensorsError(
          fmt::format("serialize_safetensors: tensor '{}' has an invalid shape", name));
    }
    if (t.bytes.size() != static_cast<std::uint64_t>(needed)) {
      throw SafetensorsError(fmt::format(
          "serialize_safetensors: tensor '{}' holds {} bytes, its shape and dtype need {}", name,
          t.bytes.size(), needed));
    }
    header[name] = entry_json(t, offset);
    offset += t.bytes.size();
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  std::string out(8, '\0');
  std::uint64_t len = text.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((len >> (8 * i)) & 0xff);
  out += text;
  out.reserve(out.size() + offset);
  for (const auto& [name, t] : file.tensors) {
    out.append(reinterpret_cast<const char*>(t.bytes.data()), t.bytes.size());
  }
  return out;
}

TensorFile parse_safetensors(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 8) {
    throw SafetensorsError(
        fmt::format("safetensors '{}': truncated: {} bytes, fewer than the 8-byte header length",
                    name, bytes.size()));
  }
  const std::uint64_t header_len =
      read_u64_le(reinterpret_cast<const unsigned char*>(bytes.data()));
  if (header_len > kMaxSafetensorsHeader || header_len > bytes.size() - 8) {
    throw SafetensorsError(fmt::format(
        "safetensors '{}': header length {} exceeds the {} bytes after it (or the {} byte limit)",
        name, header_len, bytes.size() - 8, kMaxSafetensorsHeader));
  }
  TensorFile out;
  const std::uint64_t data_start = 8 + header_len;
  const std::vector<Entry> entries =
      parse_header(bytes.substr(8, header_len), bytes.size() - data_start, name, &out);
  for (const Entry& e : entries) {
    Tensor t;
    t.dtype = e.dtype;
    t.shape = e.shape;
    t.bytes.assign(bytes.begin() + static_cast<std::ptrdiff_t>(data_start + e.begin),
                   bytes.begin() + static_cast<std::ptrdiff_t>(data_start + e.end));
    out.tensors.emplace(e.name, std::move(t));
  }
  return out;
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::random_device rd;
  const fs::path tmp =
      target.parent_path() / fmt::format(".{}.tmp{}{}", target.filename().string(), rd(), rd());
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) {
      throw Error(
          fmt::format("cannot write '{}': cannot create temporary file '{}'", path, tmp.string()));
    }
    const bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
                    std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(fmt::format("cannot write '{}': writing the temporary file failed", path));
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(fmt::format("cannot write '{}': rename failed ({})", path, ec.message()));
  }
}

void write_safetensors(const TensorFile& file, const std::string& path) {
  const std::string bytes = serialize_safetensors(file);
  try {
    write_file_atomically(path, bytes);
  } catch (const SafetensorsError&) {
    throw;
  } catch (const Error& e) {
    throw SafetensorsError(fmt::format("safetensors: {}", e.what()));
  }
}

TensorFile read_safetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SafetensorsError(fmt::format("safetensors '{}': cannot open the file", path));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 8) {
    throw SafetensorsError(
        fmt::format("safetensors '{}': truncated: {} bytes, fewer than the 8-byte header length",
                    path, size < 0 ? 0 : size));
  }
  unsigned char len_bytes[8];
  in.read(reinterpret_cast<char*>(len_bytes), 8);
  const std::uint64_t header_len = read_u64_le(len_bytes);
  const std::uint64_t file_size = static_cast<std::uint64_t>(size);
  if (!in || header_len > kMaxSafetensorsHeader || header_len > file_size - 8) {
    throw SafetensorsError(fmt::format(
        "safetensors '{}': header length {} exceeds the {} bytes after it (or the {} byte limit)",
        path, header_len, file_size - 8, kMaxSafetensorsHeader));
  }
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  if (!in) throw SafetensorsError(fmt::format("safetensors '{}': cannot read the header", path));
  TensorFile out;
  const std::uint64_t data_start = 8 + header_len;
  const std::vector<Entry> entries = parse_header(header, file_size - data_start, path, &out);
  for (const Entry& e : entries) {
    Tensor t;
    t.dtype = e.dtype;
    t.shape = e.shape;
    t.bytes.resize(e.end - e.begin);
    in.seekg(static_cast<std::streamoff>(data_start + e.begin));
    in.read(reinterpret_cast<char*>(t.bytes.data()), static_cast<std::streamsize>(t.bytes.size()));
    if (!in) {
      throw SafetensorsError(
          fmt::format("safetensors '{}': cannot read the bytes of tensor '{}'", path, e.name));
    }
    out.tensors.emplace(e.name, std::move(t));
  }
  return out;
}

}  // namespace hood_cloth
