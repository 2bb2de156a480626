// Runs the `excellgen` tool (EXG_CLI_PATH) with arguments and captures its
// combined output and exit code, for tests of the command-line contract.
#pragma once

#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace exg::test {

struct RunResult {
  int exit_code;
  std::string out;
};

// Runs a shell command line, capturing stdout and stderr together.
inline RunResult run_command(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  RunResult r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  // Under the validation layer (tests/validation/run.sh) a child's messages go
  // to this process's output, which that script scans.
  if (r.out.find("Validation Error") != std::string::npos || r.out.find("Validation Warning") != std::string::npos)
    std::fwrite(r.out.data(), 1, r.out.size(), stdout);
  return r;
}

inline RunResult run_cli(const std::string& args) { return run_command(std::string(EXG_CLI_PATH) + " " + args); }

}  // namespace exg::test
