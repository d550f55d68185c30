// A fresh temporary folder per test (or per test binary), removed with its contents at the end.
#pragma once

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace hood_cloth::testing {

class TempDir {
 public:
  /// A new folder under the system temp dir; throws std::runtime_error when none can be made.
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "hood_cloth_test_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  /// Path of `name` (relative) inside the folder.
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  /// Writes `contents` byte for byte to `name` (parent folders created) and returns its path.
  std::string write(const std::string& name, const std::string& contents) const {
    const std::filesystem::path p = path_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    return p.string();
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace hood_cloth::testing
