// Interrupted writes: `bake`, `generate --out` and `convert` killed with SIGKILL
// at several moments of their run leave the target either as it was or as the
// complete new file (byte-identical to an uninterrupted run: outputs are
// deterministic), never a partial one; the killed runs' temporary files are
// swept by the next write.
#include <doctest/doctest.h>

#include <dirent.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fcntl.h>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "support/run_cli.h"
#include "support/trained_bundle.h"

namespace {

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void put(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The CLI as a child of this process (exec'd directly, so the pid is the tool's).
pid_t spawn_cli(const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    const std::string line = "exec " + std::string(EXG_CLI_PATH) + " " + args;
    execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

size_t temporaries_of(const std::string& folder, const std::string& name) {
  size_t n = 0;
  DIR* d = opendir(folder.c_str());
  if (!d) return 0;
  while (const dirent* e = readdir(d)) n += std::string(e->d_name).rfind(name + ".tmp.", 0) == 0;
  closedir(d);
  return n;
}

// Runs `args` (which writes `target`) once to completion for the reference
// bytes and duration, then kills it at fractions of that duration.
void kill_at_moments(const std::string& args, const std::string& folder, const std::string& name) {
  const std::string target = folder + "/" + name;
  const std::vector<char> old_bytes(4096, 'o');  // what the target held before
  put(target, old_bytes);
  const auto t0 = std::chrono::steady_clock::now();
  const exg::test::RunResult full = exg::test::run_cli(args);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE_MESSAGE(full.exit_code == 0, full.out);
  const std::vector<char> new_bytes = bytes_of(target);
  REQUIRE(new_bytes.size() > 1000);
  REQUIRE(new_bytes != old_bytes);
  int kept_old = 0, got_new = 0;
  for (double fraction : {0.05, 0.25, 0.5, 0.75, 0.9, 0.97, 1.0, 1.05}) {
    put(target, old_bytes);
    const pid_t pid = spawn_cli(args);
    REQUIRE(pid > 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * seconds));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::vector<char> now = bytes_of(target);
    const bool is_old = now == old_bytes, is_new = now == new_bytes;
    CHECK_MESSAGE((is_old || is_new), args << ": killed at " << fraction << " of " << seconds << " s left " << now.size()
                                            << " bytes, neither the old file nor the new one");
    kept_old += is_old;
    got_new += is_new;
  }
  MESSAGE(args << ": " << seconds << " s a run; killed 8 times: " << kept_old << " left the old file, " << got_new
               << " the complete new one");
  CHECK(kept_old > 0);  // the early kills did interrupt the run
  // The next write sweeps the killed runs' temporaries.
  REQUIRE(exg::test::run_cli(args).exit_code == 0);
  CHECK(temporaries_of(folder, name) == 0);
  CHECK(bytes_of(target) == new_bytes);
}

}  // namespace

TEST_CASE("atomic writes: bake, generate --out and convert killed at any moment leave the old file or the new one") {
  char tmpl[] = "/tmp/exg_kill_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  const std::string folder = tmpl, plant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
  // A planted temporary of a dead process (pid 2^22 + 1 is above Linux's pid_max
  // default range, so no live process has it) is swept too.
  put(folder + "/plant.exgb.tmp.4194305", std::vector<char>(10, 'x'));
  kill_at_moments("bake " + plant + " --out " + folder + "/plant.exgb --iterations 0 --threads 1", folder, "plant.exgb");
  kill_at_moments("generate " + exg::test::tiny_trained_bundle() + " --volume exemplar --fast --seed 2 --threads 1 --out " +
                    folder + "/generated.ply",
                  folder, "generated.ply");
  kill_at_moments("convert " + plant + " --out " + folder + "/plant.spz", folder, "plant.spz");
  std::system(("rm -rf '" + folder + "'").c_str());
}
