// safetensors reader/writer: round trip, atomic write, and every malformed-file error.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../common/temp_dir.h"
#include "hood_cloth/model/safetensors.h"

namespace hood_cloth {
namespace {

TensorFile sample_file() {
  TensorFile f;
  f.metadata["note"] = "hello";
  f.tensors["a"] = Tensor::from_f32({2, 3}, {1, 2, 3, 4, 5, 6});
  f.tensors["b"] = Tensor::from_f64({1}, {0.125});
  Tensor idx;
  idx.dtype = DType::kI64;
  idx.shape = {2};
  idx.bytes.resize(16);
  const std::int64_t v[2] = {-7, 1LL << 40};
  std::memcpy(idx.bytes.data(), v, 16);
  f.tensors["idx"] = idx;
  f.tensors["empty"] = Tensor::from_f32({0, 4}, {});
  return f;
}

// A file whose header is `header` (any JSON text) followed by `data_bytes` zero bytes.
std::string with_header(const std::string& header, size_t data_bytes) {
  std::string out(8, '\0');
  const std::uint64_t len = header.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((len >> (8 * i)) & 0xff);
  return out + header + std::string(data_bytes, '\0');
}

void expect_error(const std::string& bytes, const std::string& fragment) {
  try {
    parse_safetensors(bytes, "bad.safetensors");
    FAIL() << "no error for: " << fragment;
  } catch (const SafetensorsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.safetensors"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(Safetensors, RoundTripInMemoryKeepsEverything) {
  const TensorFile f = sample_file();
  const std::string bytes = serialize_safetensors(f);
  // Header length field + 8-byte aligned header, then 24 + 8 + 16 + 0 data bytes.
  std::uint64_t len = 0;
  std::memcpy(&len, bytes.data(), 8);
  EXPECT_EQ(len % 8, 0u);
  EXPECT_EQ(bytes.size(), 8 + len + 48);
  const TensorFile g = parse_safetensors(bytes, "mem");
  EXPECT_EQ(g.metadata, f.metadata);
  ASSERT_EQ(g.tensors.size(), f.tensors.size());
  for (const auto& [name, t] : f.tensors) {
    const Tensor& u = g.tensors.at(name);
    EXPECT_EQ(u.dtype, t.dtype) << name;
    EXPECT_EQ(u.shape, t.shape) << name;
    EXPECT_EQ(u.bytes, t.bytes) << name;
  }
  EXPECT_EQ(g.tensors.at("a").to_f32("a")[5], 6.0f);
  EXPECT_THROW(g.tensors.at("a").to_f64("a"), SafetensorsError);
}

TEST(Safetensors, FileRoundTripIsAtomicAndLeavesNoTemporaryFile) {
  testing::TempDir dir;
  const std::string path = dir.file("m.safetensors");
  write_safetensors(sample_file(), path);
  write_safetensors(sample_file(), path);  // overwrite in place
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  const TensorFile g = read_safetensors(path);
  EXPECT_EQ(g.tensors.at("b").to_f64("b")[0], 0.125);
  EXPECT_THROW(write_safetensors(sample_file(), dir.file("missing_dir/x.safetensors")),
               SafetensorsError);
}

TEST(Safetensors, ReadsHeaderWrittenByOtherTools) {
  // Key order, spacing and the absence of metadata as another writer may produce them.
  const std::string h = R"({ "w" : {"shape":[2],"dtype":"F32","data_offsets":[0,8]} })";
  std::string bytes = with_header(h, 8);
  const float v[2] = {1.5f, -2.0f};
  std::memcpy(&bytes[bytes.size() - 8], v, 8);
  const TensorFile g = parse_safetensors(bytes, "x");
  EXPECT_EQ(g.tensors.at("w").to_f32("w")[1], -2.0f);
}

TEST(Safetensors, TruncatedFilesAreRejected) {
  const std::string bytes = serialize_safetensors(sample_file());
  expect_error(bytes.substr(0, 5), "truncated");
  expect_error(bytes.substr(0, 20), "header length");
  // Cut inside the data: the last tensor's offsets now lie beyond the data.
  expect_error(bytes.substr(0, bytes.size() - 3), "outside");
  testing::TempDir dir;
  const std::string path = dir.file("t.safetensors");
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 3);
  try {
    read_safetensors(path);
    FAIL();
  } catch (const SafetensorsError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  EXPECT_THROW(read_safetensors(dir.file("absent.safetensors")), SafetensorsError);
}

TEST(Safetensors, LyingHeadersAreRejected) {
  // Length field far beyond the file and beyond the limit: rejected before allocating.
  std::string huge(8, '\xff');
  expect_error(huge + "{}", "header length");
  expect_error(with_header("not json", 0), "not valid JSON");
  expect_error(with_header("[1, 2]", 0), "not a JSON object");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[2]}})", 8), "data_offsets");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,12]}})", 12),
               "needs 8");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", 8),
               "outside");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                           R"("b":{"dtype":"F32","shape":[1],"data_offsets":[2,6]}})",
                           8),
               "overlap");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8), "hole");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 8),
               "cover 4 bytes");
  expect_error(with_header(R"({"__metadata__":{"k":3}})", 0), "not a string");
}

TEST(Safetensors, WrongDtypeAndShapeAreRejected) {
  expect_error(with_header(R"({"a":{"dtype":"BF16","shape":[2],"data_offsets":[0,4]}})", 4),
               "unsupported dtype");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", 8),
               "non-negative");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[1.5],"data_offsets":[0,8]}})", 8),
               "non-negative");
  expect_error(with_header(R"({"a":{"dtype":"F32","shape":[4611686018427387904, 8],)"
                           R"("data_offsets":[0,8]}})",
                           8),
               "overflows");
  // 2^61 doubles are 2^64 bytes, which wrapped around to 0 and matched empty offsets.
  expect_error(with_header(R"({"a":{"dtype":"F64","shape":[2305843009213693952],)"
                           R"("data_offsets":[0,0]}})",
                           0),
               "overflows");
  // A shape that needs more bytes than its offsets span.
  expect_error(with_header(R"({"a":{"dtype":"F64","shape":[2],"data_offsets":[0,8]}})", 8),
               "needs 16");
}

// Found with fuzz_safetensors on a crafted 2 MB file (a deep "shape"): the message dumped it, and
// nlohmann's dump() recursed once per bracket until the stack overflowed.
TEST(Safetensors, DeeplyNestedValuesGiveABriefMessage) {
  const size_t depth = 300000;  // far past what dump() recursed through on an 8 MB stack
  const std::string deep = std::string(depth, '[') + std::string(depth, ']');
  expect_error(
      with_header(R"({"a":{"dtype":"F32","shape":)" + deep + R"(,"data_offsets":[0,0]}})", 0),
      "shape [[...]] has an extent");
  expect_error(with_header(R"({"a":{"dtype":)" + deep + R"(,"shape":[],"data_offsets":[0,4]}})", 4),
               "unsupported dtype [[...]]");
}

TEST(Safetensors, SerializeRejectsInconsistentTensors) {
  TensorFile f;
  Tensor t;
  t.dtype = DType::kF32;
  t.shape = {3};
  t.bytes.resize(8);
  f.tensors["a"] = t;
  EXPECT_THROW(serialize_safetensors(f), SafetensorsError);
  EXPECT_THROW(Tensor::from_f32({2, 2}, {1, 2, 3}), SafetensorsError);
  TensorFile wrapping;  // 2^61 doubles: the byte count wrapped around to 0
  Tensor huge;
  huge.dtype = DType::kF64;
  huge.shape = {std::int64_t{1} << 61};
  wrapping.tensors["a"] = huge;
  EXPECT_THROW(serialize_safetensors(wrapping), SafetensorsError);
}

}  // namespace
}  // namespace hood_cloth
