#include "base/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace rewardc::base {

namespace fs = std::filesystem;

namespace {

// Writes every byte to fd, retrying short writes and interrupted calls.
bool WriteAll(int fd, const std::string& data) {
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

Status WriteFileAtomic(const std::string& path, const std::string& data) {
  const fs::path target(path);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // the temporary file: written in full and on disk before it gets the name
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Status::Error("cannot write `" + tmp + "`: " + std::strerror(errno));
  const bool written = WriteAll(fd, data) && ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  if (!written) {
    ::unlink(tmp.c_str());
    return Status::Error("cannot write `" + tmp + "`: " + std::strerror(saved));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string message =
        "cannot rename `" + tmp + "` to `" + path + "`: " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return Status::Error(message);
  }
  // the rename itself: sync the folder so the new name survives a crash
  const std::string folder = target.has_parent_path() ? target.parent_path().string() : ".";
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
  return Status::Ok();
}

Expected<std::string> ReadFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Unexpected("cannot read `" + path + "`: it is a folder");
  if (!fs::exists(path, ec)) return Unexpected("cannot read `" + path + "`: no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Unexpected("cannot read `" + path + "`: " + std::strerror(errno));
  std::string data(std::istreambuf_iterator<char>(in), (std::istreambuf_iterator<char>()));
  if (in.bad()) return Unexpected("cannot read `" + path + "`: " + std::strerror(errno));
  return data;
}

bool FileExists(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

bool IsTemporaryName(const std::string& file_name) {
  return file_name.find(".tmp.") != std::string::npos;
}

}  // namespace rewardc::base
