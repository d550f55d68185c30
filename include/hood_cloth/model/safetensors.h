// Reading and writing the safetensors format (https://github.com/huggingface/safetensors): an
// 8-byte little-endian header length N, N bytes of JSON header, then the raw little-endian tensor
// bytes. The header maps each tensor name to {"dtype", "shape", "data_offsets": [begin, end]}
// (offsets relative to the start of the byte buffer) and may hold "__metadata__", a map of
// strings to strings. This is the file format of trained hood_cloth models (see model_file.h).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a safetensors file that cannot be read or written; what() names the file and the
/// reason (truncated, malformed header, lying offsets, unsupported dtype, ...).
class SafetensorsError : public Error {
 public:
  using Error::Error;
};

/// Element types this reader and writer support (the safetensors names are F32, F64, I32, I64,
/// U8).
enum class DType { kF32, kF64, kI32, kI64, kU8 };

/// The safetensors name of `dtype` ("F32", ...).
const char* dtype_name(DType dtype);
/// Bytes per element of `dtype`.
int dtype_size(DType dtype);

/// One tensor: element type, shape (row-major) and its bytes, little-endian.
struct Tensor {
  DType dtype = DType::kF32;
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> bytes;

  /// Number of elements (product of the shape; 1 for a scalar of shape []).
  std::int64_t numel() const;
  /// A float32 tensor of `shape` holding `values` (numel(shape) of them). Throws
  /// SafetensorsError when the counts differ.
  static Tensor from_f32(std::vector<std::int64_t> shape, const std::vector<float>& values);
  /// A float64 tensor of `shape` holding `values`. Throws SafetensorsError when the counts differ.
  static Tensor from_f64(std::vector<std::int64_t> shape, const std::vector<double>& values);
  /// The values of a float32 tensor. Throws SafetensorsError naming `name` for another dtype.
  std::vector<float> to_f32(const std::string& name) const;
  /// The values of a float64 tensor. Throws SafetensorsError naming `name` for another dtype.
  std::vector<double> to_f64(const std::string& name) const;
};

/// The content of one safetensors file.
struct TensorFile {
  std::map<std::string, std::string> metadata;  ///< "__metadata__" (string values only)
  std::map<std::string, Tensor> tensors;
};

/// Largest header accepted (bytes), as the reference implementation limits it: protects against
/// a lying length field before anything is allocated.
constexpr std::uint64_t kMaxSafetensorsHeader = 100u << 20;

/// The file bytes of `file`: tensors laid out in name order, header padded with spaces to a
/// multiple of 8 bytes. Throws SafetensorsError when a tensor's byte count does not match its
/// shape and dtype, a shape has a negative extent, or a name is empty or "__metadata__".
std::string serialize_safetensors(const TensorFile& file);

/// Parses the bytes of a safetensors file; `name` (e.g. the path) is used in error messages.
/// Everything is checked before the tensor data is allocated: the header length against the
/// bytes present and kMaxSafetensorsHeader, the JSON, each entry's dtype (one of DType), shape
/// (non-negative extents, no overflow), data_offsets (begin <= end <= buffer size, end - begin =
/// numel * element size), that the tensors neither overlap nor leave holes and cover the buffer
/// exactly, and that metadata values are strings. Throws SafetensorsError naming `name` and the
/// tensor on any violation.
TensorFile parse_safetensors(const std::string& bytes, const std::string& name);

/// Writes `file` to `path` atomically: to a temporary file in the same folder, flushed, then
/// renamed over `path`, so a reader never sees a partial file. Throws SafetensorsError naming
/// `path` when it cannot be written (and removes the temporary file).
void write_safetensors(const TensorFile& file, const std::string& path);

/// Reads and parses `path` (see parse_safetensors); the header length is checked against the
/// file size before the header is read. Throws SafetensorsError naming `path` when the file is
/// missing, unreadable or malformed.
TensorFile read_safetensors(const std::string& path);

/// Writes `contents` to `path` atomically (temporary file in the same folder + rename). Throws
/// Error naming `path` on failure. Shared by the model and checkpoint writers.
void write_file_atomically(const std::string& path, const std::string& contents);

}  // namespace hood_cloth
