// Minimal command-line parsing: positional arguments plus "--name value" and
// "--flag" options, with errors that name the option and what was wrong.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg::cli {

class Args {
 public:
  // `flags` take no value; every other "--name" takes the next argument.
  Status parse(int argc, char** argv, const std::set<std::string>& valued, const std::set<std::string>& flags);

  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  // Integer option within [lo, hi]; an error names the option and the range.
  Status get_int(const std::string& name, long lo, long hi, long fallback, long& out) const;
  // Comma-separated floats, exactly `count` of them.
  Status get_floats(const std::string& name, size_t count, std::vector<float>& out) const;
  // Comma-separated non-negative integers below `limit` (any count).
  Status get_uint_list(const std::string& name, uint32_t limit, std::vector<uint32_t>& out) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
};

}  // namespace exg::cli
