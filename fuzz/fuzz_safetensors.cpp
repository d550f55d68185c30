// libFuzzer harness: parse_safetensors() and read_safetensors() (the same bytes through a file:
// both must agree), then model_from_tensors() on what parses. Any exception other than
// hood_cloth::Error, or a parsed tensor whose bytes do not match its shape, is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_common.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/model/safetensors.h"

namespace {

std::string temp_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/hood_fuzz_safetensors." +
           std::to_string(getpid());
  }();
  return path;
}

void check(const hood_cloth::TensorFile& file) {
  for (const auto& [name, t] : file.tensors) {
    const std::int64_t numel = t.numel();
    if (numel < 0 ||
        t.bytes.size() != static_cast<std::uint64_t>(numel) *
                              static_cast<std::uint64_t>(hood_cloth::dtype_size(t.dtype))) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  bool parsed = false;
  hood_cloth::TensorFile file;
  try {
    file = hood_cloth::parse_safetensors(bytes, "fuzz");
    parsed = true;
    check(file);
    hood_cloth::fuzz::accepted("safetensors");
  } catch (const hood_cloth::Error& e) {
    hood_cloth::fuzz::rejected(e);
  }

  // The file reader takes its own path through the same checks: it must agree.
  const std::string path = temp_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) std::abort();
  std::fclose(f);
  try {
    const hood_cloth::TensorFile from_file = hood_cloth::read_safetensors(path);
    if (!parsed || from_file.metadata != file.metadata ||
        from_file.tensors.size() != file.tensors.size()) {
      std::abort();
    }
    for (const auto& [name, t] : from_file.tensors) {
      const auto it = file.tensors.find(name);
      if (it == file.tensors.end() || it->second.bytes != t.bytes || it->second.shape != t.shape ||
          it->second.dtype != t.dtype) {
        std::abort();
      }
    }
  } catch (const hood_cloth::Error&) {
    if (parsed) std::abort();
  }
  std::remove(path.c_str());

  if (!parsed) return 0;
  try {
    const hood_cloth::ModelData model = hood_cloth::model_from_tensors(file, "fuzz");
    (void)model;
    hood_cloth::fuzz::accepted("model");
  } catch (const hood_cloth::Error& e) {
    hood_cloth::fuzz::rejected(e);
  }
  return 0;
}
