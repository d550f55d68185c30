// Resolving URDF/ROS resource URIs (package://, file://, plain paths) to local files, without ROS.
#pragma once

#include <map>
#include <string>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown when a resource URI cannot be resolved to an existing file; what() names the URI and
/// the reason.
class ResourceError : public Error {
 public:
  using Error::Error;
};

/// Resolves resource URIs as URDF mesh filenames use them. Package lookups are cached, so one
/// resolver per URDF keeps a ROS_PACKAGE_PATH crawl to once per package. Not thread-safe.
class ResourceResolver {
 public:
  /// `base_dir`: folder that relative paths resolve against (empty: the working directory).
  /// `package_paths`: package name -> directory, consulted before ROS_PACKAGE_PATH.
  explicit ResourceResolver(std::string base_dir,
                            std::map<std::string, std::string> package_paths = {});

  /// Path of an existing regular file for `uri`:
  /// - `package://NAME/rel`: rel under package_dir(NAME);
  /// - `file:///abs/path` (absolute) or `file://rel/path` (against base_dir);
  /// - a plain absolute path, or a relative one against base_dir.
  /// Throws ResourceError naming `uri` for other schemes, an unknown package, a missing file.
  std::string resolve(const std::string& uri);

  /// Directory of package `name`: package_paths[name] if listed, else the first folder called
  /// `name` holding a package.xml found in the ROS_PACKAGE_PATH entries (each entry is checked
  /// as a package itself, then for `entry/name`, then crawled, skipping hidden folders, folders
  /// with a CATKIN_IGNORE and the insides of other packages). Throws ResourceError when none
  /// is found.
  std::string package_dir(const std::string& name);

 private:
  std::string base_dir_;
  std::map<std::string, std::string> packages_;  // given and found so far
};

}  // namespace hood_cloth
