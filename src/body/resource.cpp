#include "hood_cloth/body/resource.h"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <utility>
#include <vector>

namespace hood_cloth {
namespace {

namespace fs = std::filesystem;

constexpr char kPackageScheme[] = "package://";
constexpr char kFileScheme[] = "file://";
// Bounds the ROS_PACKAGE_PATH crawl: symlinked workspaces are followed, so a link cycle must
// not recurse forever.
constexpr int kMaxCrawlDepth = 16;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

bool is_package(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "package.xml", ec);
}

// Depth-first crawl of one ROS_PACKAGE_PATH entry for a package folder called `name`, with
// rospack's rules: packages are not descended into, hidden and CATKIN_IGNOREd folders skipped.
bool crawl(const fs::path& root, const std::string& name, fs::path& found) {
  std::error_code ec;
  fs::recursive_directory_iterator it(root,
                                      fs::directory_options::follow_directory_symlink |
                                          fs::directory_options::skip_permission_denied,
                                      ec);
  if (ec) return false;
  for (const fs::recursive_directory_iterator end; it != end; it.increment(ec)) {
    if (ec) return false;
    const fs::path& dir = it->path();
    if (!it->is_directory(ec)) continue;
    const std::string base = dir.filename().string();
    if (base.empty() || base[0] == '.' || fs::exists(dir / "CATKIN_IGNORE", ec) ||
        it.depth() >= kMaxCrawlDepth) {
      it.disable_recursion_pending();
      continue;
    }
    if (is_package(dir)) {
      if (base == name) {
        found = dir;
        return true;
      }
      it.disable_recursion_pending();
    }
  }
  return false;
}

}  // namespace

ResourceResolver::ResourceResolver(std::string base_dir,
                                   std::map<std::string, std::string> package_paths)
    : base_dir_(std::move(base_dir)), packages_(std::move(package_paths)) {}

std::string ResourceResolver::package_dir(const std::string& name) {
  if (auto it = packages_.find(name); it != packages_.end()) return it->second;
  const char* env = std::getenv("ROS_PACKAGE_PATH");
  const std::string search = env ? env : "";
  // Cheap candidates first in every entry, so the usual layouts never pay for a crawl.
  std::vector<fs::path> entries;
  for (size_t begin = 0; begin <= search.size();) {
    size_t end = search.find(':', begin);
    if (end == std::string::npos) end = search.size();
    if (end > begin) {
      fs::path entry(search.substr(begin, end - begin));
      if (entry.filename().empty()) entry = entry.parent_path();  // "dir/" -> "dir"
      entries.push_back(entry);
    }
    begin = end + 1;
  }
  for (const fs::path& entry : entries) {
    fs::path candidate;
    if (entry.filename() == name && is_package(entry)) {
      candidate = entry;
    } else if (is_package(entry / name)) {
      candidate = entry / name;
    }
    if (!candidate.empty()) return packages_[name] = candidate.string();
  }
  for (const fs::path& entry : entries) {
    fs::path found;
    if (crawl(entry, name, found)) return packages_[name] = found.string();
  }
  throw ResourceError(fmt::format(
      "package '{}' not found: not in the given package paths, and no folder '{}' with a "
      "package.xml under ROS_PACKAGE_PATH='{}'",
      name, name, search));
}

std::string ResourceResolver::resolve(const std::string& uri) {
  fs::path path;
  if (starts_with(uri, kPackageScheme)) {
    const std::string rest = uri.substr(sizeof(kPackageScheme) - 1);
    const size_t slash = rest.find('/');
    if (slash == 0 || slash == std::string::npos || slash + 1 == rest.size()) {
      throw ResourceError(
          fmt::format("'{}': a package URI needs the form package://NAME/path/to/file", uri));
    }
    try {
      path = fs::path(package_dir(rest.substr(0, slash))) / rest.substr(slash + 1);
    } catch (const ResourceError& e) {
      throw ResourceError(fmt::format("'{}': {}", uri, e.what()));
    }
  } else if (starts_with(uri, kFileScheme)) {
    path = uri.substr(sizeof(kFileScheme) - 1);
    if (path.empty()) throw ResourceError(fmt::format("'{}': empty file URI", uri));
  } else {
    const size_t scheme = uri.find("://");
    if (scheme != std::string::npos) {
      throw ResourceError(
          fmt::format("'{}': unsupported URI scheme '{}' (use package://, file:// or a path)", uri,
                      uri.substr(0, scheme)));
    }
    if (uri.empty()) throw ResourceError("empty resource path");
    path = uri;
  }
  if (path.is_relative()) path = fs::path(base_dir_) / path;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw ResourceError(fmt::format("'{}': file '{}' does not exist", uri, path.string()));
  }
  if (!fs::is_regular_file(path, ec)) {
    throw ResourceError(fmt::format("'{}': '{}' is not a regular file", uri, path.string()));
  }
  return path.lexically_normal().string();
}

}  // namespace hood_cloth
