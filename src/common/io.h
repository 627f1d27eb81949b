// File helpers shared by every writer: atomic writes (temporary file in the
// same folder, then rename, so a reader or an interrupted run never sees a
// half-written file), whole-file reads with a clear error, and the one
// number format used in all result files (so that runs are byte-identical).
#pragma once

#include <cstddef>
#include <string>

namespace pf {

// Writes `content` to `path` atomically. Throws pf::Error naming the path.
// `path` must be a regular file or not exist: a symlink, device, FIFO,
// socket or folder there is refused (the rename would replace it with a
// regular file), so `--out /dev/null` is an error, not a new /dev/null.
void WriteFileAtomic(const std::string& path, const std::string& content);

// The most a file of one kind may hold, and the kind's name for messages.
// A larger file (or an endless stream such as /dev/zero) is refused with
// "'FILE' is larger than N MiB, the most KIND may be" before it fills memory.
struct FileLimit {
  std::size_t bytes;
  const char* kind;
};
inline constexpr std::size_t kMiB = std::size_t{1} << 20;
inline constexpr FileLimit kConfigFileLimit{16 * kMiB, "a config, conditions or sweep file"};
inline constexpr FileLimit kPathFileLimit{256 * kMiB, "a path CSV"};
inline constexpr FileLimit kRoadMapFileLimit{512 * kMiB, "an OpenDRIVE map"};
inline constexpr FileLimit kPolicyFileLimit{1024 * kMiB, "a policy file"};
inline constexpr FileLimit kCheckpointFileLimit{32 * 1024 * kMiB, "a checkpoint"};
inline constexpr FileLimit kDataFileLimit{1024 * kMiB, "a result or log file"};

// Reads a whole file of at most limit.bytes; throws pf::Error naming the
// path if it cannot or if the file is larger.
std::string ReadFile(const std::string& path, FileLimit limit = kDataFileLimit);

// pf::Error unless `path` is a regular file or does not exist (what
// WriteFileAtomic accepts); for outputs written by other programs.
void CheckOutputPath(const std::string& path);

// Creates a folder and its parents; throws pf::Error if that fails.
void MakeDirs(const std::string& path);

bool FileExists(const std::string& path);

// Removes `path` if it is a regular file (a link, folder or nothing there is
// left alone); throws pf::Error naming it if the removal fails.
void RemoveRegularFile(const std::string& path);

// Shortest round-trip-safe decimal of a double ("%.17g" trimmed); used where
// values are read back (paths, configs).
std::string FormatExact(double v);

// Fixed "%.6f"-like short form for human tables and per-step CSVs.
std::string FormatFixed(double v, int decimals);

}  // namespace pf
