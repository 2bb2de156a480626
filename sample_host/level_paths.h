// Where a level may read from. A level (a mod, a downloaded map) names bundles
// and glTF buffers by path; those paths resolve against the level's folder and
// must stay inside a root the host gives (by default that folder): absolute
// paths, ".." past the root, symlinks leading out of it, and anything that is
// not a regular file (a directory, a device, a pipe) are refused with the reason.
#pragma once

#include <string>

namespace level {

class PathRoot {
 public:
  // root: the folder every path must stay inside (made canonical here).
  explicit PathRoot(const std::string& root);
  const std::string& root() const { return root_; }  // canonical, ending in '/'; empty when it does not exist

  // A path a level names (relative to `folder`, itself inside the root):
  // true with the canonical file path, or false with why it is refused.
  bool resolve(const std::string& folder, const std::string& reference, std::string& resolved, std::string& why) const;
  // A path already joined to its folder (as glTF buffer loading forms them).
  bool check(const std::string& joined, std::string& resolved, std::string& why) const;

 private:
  std::string given_;
  std::string root_;          // canonical
  std::string lexical_root_;  // absolute as given, symlinks kept
};

// The folder part of a file path ("" or ending in '/').
std::string folder_of(const std::string& path);

}  // namespace level
