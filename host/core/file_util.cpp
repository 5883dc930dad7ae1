#include "host/core/file_util.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace facexfer::io {

Result<std::string> read_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return error(name + ": is a folder, expected a file");
  // POSIX I/O: one fstat and one read loop, no stream overhead (the rig loader reads ~155 MB).
  int fd = ::open(name.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return error(name + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    int e = errno;
    ::close(fd);
    return error(name + ": cannot read: " + std::strerror(e));
  }
  std::string data;
  data.resize(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (got < data.size()) {
    ssize_t n = ::read(fd, data.data() + got, data.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      int e = errno;
      ::close(fd);
      return error(name + ": cannot read: " + std::strerror(e));
    }
    if (n == 0) break;  // the file shrank while we read it
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  data.resize(got);
  return data;
}

namespace {

// Makes and removes a file in `dir` ("." when empty); the error names `what` (the path asked).
Status try_file_in(const std::filesystem::path& dir, const std::string& what) {
  const std::filesystem::path d = dir.empty() ? std::filesystem::path(".") : dir;
  std::error_code ec;
  if (!std::filesystem::exists(d, ec))
    return error(what + ": cannot write there: the folder '" + d.string() + "' does not exist");
  if (!std::filesystem::is_directory(d, ec)) return error(what + ": cannot write there: '" + d.string() + "' is not a folder");
  const std::string probe = (d / (".facexfer-write-check-" + std::to_string(::getpid()))).string();
  int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0 && errno == EEXIST) return ok_status();  // another check of this process, at this moment
  if (fd < 0) return error(what + ": cannot write in '" + d.string() + "': " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
  return ok_status();
}

}  // namespace

Status check_can_write(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return error(path.string() + ": is a folder, cannot write a file there");
  return try_file_in(path.parent_path(), path.string());
}

Status check_can_write_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    return error(dir.string() + ": is a file, not a folder to write into");
  std::filesystem::path d = dir;
  while (!d.empty() && !std::filesystem::exists(d, ec)) d = d.parent_path();
  return try_file_in(d, dir.string());
}

Status write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return error(name + ": is a folder, cannot write a file there");
  // Same folder as the target, so that rename() is atomic (never across file systems). The pid
  // and a counter keep concurrent writers (tests run in parallel) apart.
  static std::atomic<unsigned> counter{0};
  std::filesystem::path dir = path.parent_path();
  std::filesystem::path tmp = dir / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                                     "-" + std::to_string(counter++));
  const std::string tmp_name = tmp.string();
  int fd = ::open(tmp_name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const std::string where = dir.empty() ? std::string(".") : dir.string();
    return error(name + ": cannot write (creating a temporary file in '" + where + "'): " + std::strerror(errno));
  }
  auto give_up = [&](const std::string& what, int e) {
    ::close(fd);
    ::unlink(tmp_name.c_str());
    return error(name + ": " + what + ": " + std::strerror(e));
  };
  size_t put = 0;
  while (put < contents.size()) {
    ssize_t n = ::write(fd, contents.data() + put, contents.size() - put);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return give_up("cannot write", errno);
    put += static_cast<size_t>(n);
  }
  // fsync before rename: otherwise a crash can leave the new name pointing at an empty file.
  if (::fsync(fd) != 0 && errno != EINVAL) return give_up("cannot flush to disk", errno);
  if (::close(fd) != 0) {
    int e = errno;
    ::unlink(tmp_name.c_str());
    return error(name + ": cannot write: " + std::strerror(e));
  }
  if (::rename(tmp_name.c_str(), name.c_str()) != 0) {
    int e = errno;
    ::unlink(tmp_name.c_str());
    return error(name + ": cannot rename the finished temporary file into place: " + std::strerror(e));
  }
  return ok_status();
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return ext;
}

}  // namespace facexfer::io
