#include "common/io.h"

#include <fcntl.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "common/error.h"

namespace pf {

namespace {

// What a non-regular file is, for messages; nullptr for a regular file or none.
const char* NonRegularKind(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return nullptr;
  if (S_ISREG(st.st_mode)) return nullptr;
  if (S_ISLNK(st.st_mode)) return "a symbolic link";
  if (S_ISDIR(st.st_mode)) return "a folder";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "a device";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

std::string MiB(std::size_t bytes) { return std::to_string(bytes / kMiB) + " MiB"; }

}  // namespace

void CheckOutputPath(const std::string& path) {
  if (const char* kind = NonRegularKind(path))
    throw Error("cannot write '" + path + "': it is " + kind + "; an output must be a regular file or a new name");
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  CheckOutputPath(path);
  // The temporary is created new (O_EXCL, O_NOFOLLOW): never a file, link or
  // device that was there before.
  std::string tmp = path + ".tmp." + std::to_string(::getpid());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0 && errno == EEXIST && !NonRegularKind(tmp)) {  // left by a killed process of the same pid
    ::unlink(tmp.c_str());
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  }
  if (fd < 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  {
    std::FILE* f = ::fdopen(fd, "wb");
    if (!f) {
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error("cannot write '" + path + "': " + std::strerror(errno));
    }
    const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size();
    const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    std::fclose(f);
    if (!ok || !flushed) {
      std::remove(tmp.c_str());
      throw Error("cannot write '" + path + "': write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error("cannot write '" + path + "': " + reason);
  }
}

std::string ReadFile(const std::string& path, FileLimit limit) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error("'" + path + "' is a folder, not a file");
  // O_NONBLOCK: opening a FIFO nobody writes to returns at once (and reads
  // as empty) instead of hanging; the reads themselves block as usual.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  std::FILE* f = ::fdopen(fd, "rb");
  if (!f) {
    const int err = errno;
    ::close(fd);
    throw Error("cannot open '" + path + "': " + std::strerror(err));
  }
  const std::string too_large =
      "'" + path + "' is larger than " + MiB(limit.bytes) + ", the most " + limit.kind + " may be";
  struct stat st {};
  if (::fstat(::fileno(f), &st) == 0 && S_ISREG(st.st_mode) && static_cast<std::uint64_t>(st.st_size) > limit.bytes) {
    std::fclose(f);
    throw Error(too_large);
  }
  // Read in chunks, so that a stream without an end stops at the limit.
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    if (n == 0) break;
    if (out.size() + n > limit.bytes) {
      std::fclose(f);
      throw Error(too_large);
    }
    out.append(buf, n);
  }
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw Error("cannot read '" + path + "': " + std::strerror(err));
  return out;
}

void MakeDirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw Error("cannot create folder '" + path + "': " + ec.message());
}

bool FileExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

void RemoveRegularFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(std::filesystem::symlink_status(path, ec)) &&
      !std::filesystem::remove(path, ec))
    throw Error("cannot remove '" + path + "': " + ec.message());
}

std::string FormatExact(double v) {
  char buf[32];
  for (int prec = 15; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string FormatFixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  // Avoid "-0.000" which differs from "0.000" only by noise in the last bit.
  if (std::strtod(buf, nullptr) == 0.0 && buf[0] == '-') return std::string(buf + 1);
  return buf;
}

}  // namespace pf
