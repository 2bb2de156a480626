#include "cli/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace exg::cli {
namespace {

// Splits "a,b,c" into its comma-separated fields (an empty string gives one empty field).
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  size_t pos = 0;
  for (;;) {
    const size_t comma = s.find(',', pos);
    out.push_back(s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    if (comma == std::string::npos) return out;
    pos = comma + 1;
  }
}

}  // namespace

Status Args::parse(int argc, char** argv, const std::set<std::string>& valued, const std::set<std::string>& flags) {
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      const std::string name = a.substr(2);
      if (flags.count(name)) {
        values_[name] = "1";
      } else if (valued.count(name)) {
        if (i + 1 >= argc) return Status(StatusCode::invalid_argument, "option --" + name + " needs a value");
        values_[name] = argv[++i];
      } else {
        return Status(StatusCode::invalid_argument, "unknown option --" + name);
      }
    } else {
      positional_.push_back(a);
    }
  }
  return Status();
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

Status Args::get_int(const std::string& name, long lo, long hi, long fallback, long& out) const {
  out = fallback;
  auto it = values_.find(name);
  if (it == values_.end()) return Status();
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
    return Status(StatusCode::invalid_argument, "option --" + name + " must be an integer in [" + std::to_string(lo) +
                                                    ", " + std::to_string(hi) + "], got '" + it->second + "'");
  out = v;
  return Status();
}

Status Args::get_floats(const std::string& name, size_t count, std::vector<float>& out) const {
  auto it = values_.find(name);
  if (it == values_.end()) return Status();
  std::vector<float> v;
  for (const std::string& tok : split_commas(it->second)) {
    char* end = nullptr;
    const float f = std::strtof(tok.c_str(), &end);
    if (tok.empty() || *end != '\0' || !std::isfinite(f))
      return Status(StatusCode::invalid_argument, "option --" + name + ": '" + tok + "' is not a finite number");
    v.push_back(f);
  }
  if (v.size() != count)
    return Status(StatusCode::invalid_argument,
                  "option --" + name + " needs " + std::to_string(count) + " comma-separated numbers");
  out = v;
  return Status();
}

Status Args::get_uint_list(const std::string& name, uint32_t limit, std::vector<uint32_t>& out) const {
  out.clear();
  auto it = values_.find(name);
  if (it == values_.end()) return Status();
  for (const std::string& tok : split_commas(it->second)) {
    char* end = nullptr;
    errno = 0;
    const unsigned long v = std::strtoul(tok.c_str(), &end, 10);
    if (tok.empty() || tok[0] == '-' || *end != '\0' || errno == ERANGE || v >= limit)
      return Status(StatusCode::invalid_argument, "option --" + name + ": '" + tok +
                                                      "' is not an integer in [0, " + std::to_string(limit) + ")");
    out.push_back(static_cast<uint32_t>(v));
  }
  return Status();
}

}  // namespace exg::cli
