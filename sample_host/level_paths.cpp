#include "level_paths.h"

#include <sys/stat.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <vector>

namespace level {
namespace {

// realpath(3) into a std::string; empty when the path does not resolve.
std::string canonical(const std::string& path) {
  char buffer[PATH_MAX];
  return ::realpath(path.c_str(), buffer) ? std::string(buffer) : std::string();
}

// "a/./b/../c" -> "a/c"; false when ".." climbs above the start.
bool normalise(const std::string& path, std::string& out) {
  std::vector<std::string> parts;
  size_t i = 0;
  while (i <= path.size()) {
    const size_t j = std::min(path.find('/', i), path.size());
    const std::string part = path.substr(i, j - i);
    if (part == "..") {
      if (parts.empty()) return false;
      parts.pop_back();
    } else if (!part.empty() && part != ".") {
      parts.push_back(part);
    }
    i = j + 1;
  }
  out.clear();
  for (size_t k = 0; k < parts.size(); ++k) out += (k ? "/" : "") + parts[k];
  return true;
}

// The absolute, normalised spelling of a path (symlinks kept); false when ".." climbs past "/".
bool absolute_lexical(const std::string& path, std::string& out) {
  const std::string absolute = !path.empty() && path[0] == '/' ? path : canonical(".") + "/" + path;
  if (!normalise(absolute.substr(1), out)) return false;
  out = "/" + out;
  return true;
}

bool inside(const std::string& path, const std::string& root_with_slash) {
  return !root_with_slash.empty() && path.compare(0, root_with_slash.size(), root_with_slash) == 0;
}

}  // namespace

std::string folder_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

PathRoot::PathRoot(const std::string& root) : given_(root.empty() ? "." : root) {
  root_ = canonical(given_);
  if (!root_.empty() && root_.back() != '/') root_ += '/';
  if (absolute_lexical(given_, lexical_root_) && lexical_root_.back() != '/') lexical_root_ += '/';
}

bool PathRoot::check(const std::string& joined, std::string& resolved, std::string& why) const {
  if (root_.empty()) return why = "the level root " + given_ + " does not exist", false;
  if (joined.find('\0') != std::string::npos) return why = "the path holds a NUL character", false;
  if (joined.size() > 4096) return why = "the path is longer than 4096 bytes", false;
  // Lexically first: a ".." that leaves the root is refused even when the
  // file it would reach exists. The root may be spelled as given or canonical.
  std::string lexical;
  if (!absolute_lexical(joined, lexical) || !(inside(lexical, lexical_root_) || inside(lexical, root_)))
    return why = "\"..\" leads outside the level root " + root_, false;
  struct stat st;
  if (::stat(lexical.c_str(), &st) != 0) return why = "no such file (" + lexical + ")", false;
  if (S_ISDIR(st.st_mode)) return why = lexical + " is a directory, not a file", false;
  if (!S_ISREG(st.st_mode)) return why = lexical + " is not a regular file (a device, pipe or socket)", false;
  resolved = canonical(lexical);
  if (resolved.empty()) return why = "cannot resolve " + lexical, false;
  if (resolved.compare(0, root_.size(), root_) != 0)
    return why = lexical + " is a symlink to " + resolved + ", outside the level root " + root_, false;
  return true;
}

bool PathRoot::resolve(const std::string& folder, const std::string& reference, std::string& resolved,
                       std::string& why) const {
  if (reference.empty()) return why = "the path is empty", false;
  if (reference[0] == '/' || reference[0] == '\\' || (reference.size() > 1 && reference[1] == ':'))
    return why = "absolute paths are refused (\"" + reference + "\"): name files relative to the level's folder", false;
  if (reference.find("://") != std::string::npos) return why = "URLs are refused (\"" + reference + "\")", false;
  return check(folder + reference, resolved, why);
}

}  // namespace level
