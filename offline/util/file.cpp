#include "util/file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace exg {

Status read_file_bytes(const std::string& path, std::vector<uint8_t>& out) {
  out.clear();
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return make_error(StatusCode::io_error, path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(f);
    return make_error(StatusCode::io_error, path, "not a regular file");
  }
  out.resize(static_cast<size_t>(st.st_size));
  const size_t got = out.empty() ? 0 : std::fread(out.data(), 1, out.size(), f);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed || got != out.size()) {
    out.clear();
    return make_error(StatusCode::io_error, path, "read failed");
  }
  return Status();
}

namespace {

// Temporary files of earlier writes to `path` whose process is gone (killed
// mid-write): "<name>.tmp.<pid>" beside it. Removed so interrupted runs do not
// pile up partial files; a live writer's file is left alone.
void remove_stale_temporaries(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const std::string prefix = (slash == std::string::npos ? path : path.substr(slash + 1)) + ".tmp.";
  DIR* dir = opendir(folder.c_str());
  if (!dir) return;
  while (const dirent* e = readdir(dir)) {
    const std::string name = e->d_name;
    if (name.compare(0, prefix.size(), prefix) != 0 || name.size() == prefix.size() || name.size() > prefix.size() + 10)
      continue;
    char* end = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &end, 10);
    if (*end != '\0' || pid <= 0) continue;
    if (kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) unlink((folder + name).c_str());
  }
  closedir(dir);
}

// The rename itself made durable: fsync of the folder that holds the entry.
void sync_folder_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int fd = open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  fsync(fd);
  close(fd);
}

}  // namespace

// The file appears whole or not at all: written and synced under a temporary
// name in the same folder, then renamed over the target (atomic on POSIX), so
// a run killed at any moment leaves the previous file intact.
Status write_file_atomic(const std::string& path, const void* data, size_t size) {
  remove_stale_temporaries(path);
  const std::string tmp = path + ".tmp." + std::to_string(static_cast<long>(getpid()));
  unlink(tmp.c_str());  // a leftover of this pid's earlier run; O_EXCL below never follows a planted link
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  FILE* f = fd < 0 ? nullptr : fdopen(fd, "wb");
  if (!f) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) close(fd);
    return make_error(StatusCode::io_error, path, "cannot create: " + why);
  }
  const size_t put = size == 0 ? 0 : std::fwrite(data, 1, size, f);
  bool ok = put == size && std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    return make_error(StatusCode::io_error, path, "write failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return make_error(StatusCode::io_error, path, "cannot rename temporary file: " + why);
  }
  sync_folder_of(path);
  return Status();
}

}  // namespace exg
