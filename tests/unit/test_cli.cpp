// The command-line tool's contract: `name: value` lines and exit code 1 on errors.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "support/run_cli.h"

namespace {

using exg::test::RunResult;
RunResult run(const std::string& args) { return exg::test::run_cli(args); }

const std::string kPlant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";

}  // namespace

TEST_CASE("cli: info prints splats and sh_degree") {
  const RunResult r = run("info " + kPlant);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("sh_degree: 0\n") != std::string::npos);
  CHECK(r.out.find("axes: rdf") != std::string::npos);
}

TEST_CASE("cli: bad files and options exit with code 1 and a message") {
  const std::string tmp = "/tmp/exg_cli_test_trunc.ply";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n";
  }
  RunResult r = run("info " + tmp);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find(tmp) != std::string::npos);
  CHECK(r.out.find("end_header") != std::string::npos);
  r = run("info /nonexistent.splat");
  CHECK(r.exit_code == 1);
  r = run("render " + kPlant + " --out /tmp/x.png --view 99");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--view") != std::string::npos);
  r = run("render " + kPlant + " --bogus 1");
  CHECK(r.exit_code == 1);
  r = run("frobnicate");
  CHECK(r.exit_code == 1);
  std::remove(tmp.c_str());
}
