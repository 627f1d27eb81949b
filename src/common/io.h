// File helpers shared by every writer: atomic writes (temporary file in the
// same folder, then rename, so a reader or an interrupted run never sees a
// half-written file), whole-file reads with a clear error, and the one
// number format used in all result files (so that runs are byte-identical).
#pragma once

#include <string>

namespace pf {

// Writes `content` to `path` atomically. Throws pf::Error naming the path.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Reads a whole file; throws pf::Error naming the path if it cannot.
std::string ReadFile(const std::string& path);

// Creates a folder and its parents; throws pf::Error if that fails.
void MakeDirs(const std::string& path);

bool FileExists(const std::string& path);

// Shortest round-trip-safe decimal of a double ("%.17g" trimmed); used where
// values are read back (paths, configs).
std::string FormatExact(double v);

// Fixed "%.6f"-like short form for human tables and per-step CSVs.
std::string FormatFixed(double v, int decimals);

}  // namespace pf
