// Clean-up after crashed writers of a run folder (docs/reliability.md).
#pragma once

#include <string>

namespace pf {

// Removes the temporary files of interrupted atomic writes (WriteFileAtomic's
// "NAME.tmp.PID") in `dir` and its subfolders whose writer is gone: PID is
// not a live process, or is this process (whose atomic writes never leave
// one behind while it runs). Call it while holding the folder's RunLock.
// Returns the number of files removed.
int RemoveStaleTempFiles(const std::string& dir);

}  // namespace pf
