// Shared by the fuzz harnesses of the loaders (docs/reliability.md,
// "Fuzzing"). Each harness defines LLVMFuzzerTestOneInput over a real loader
// entry point; the rule it enforces on any input is the project's rule for
// bad input: the loader returns, or throws pf::Error with a one-line
// message. Anything else (a crash, a sanitizer report, another exception
// type escaping, a message of several lines, a huge allocation, a hang) is a
// finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"

namespace pf::fuzz {

// A folder of this process for the files the loaders read, under /dev/shm
// when it exists (tmpfs: a file per input costs microseconds), removed at
// exit.
const std::string& ScratchDir();

// Writes bytes to ScratchDir()/name (plainly, not atomically: this is the
// input, not a result) and returns the file's path.
std::string WriteScratchFile(const std::string& name, const std::string& bytes);
std::string WriteScratchFile(const std::string& name, const std::uint8_t* data, std::size_t size);

// Aborts with a message: input that was accepted broke a property (a
// non-finite reward, a config that does not read back, ...).
[[noreturn]] void Finding(const std::string& what);

// Runs `load`. Returns true if it returned, false if it refused the input
// with a pf::Error; a refusal whose message is empty or has a line break is
// a Finding. Other exceptions are not caught: they end the process, which
// libFuzzer and the replay driver report with the input.
template <typename Load>
bool Accepts(Load&& load) {
  try {
    load();
    return true;
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.empty() || msg.find_first_of("\r\n") != std::string::npos)
      Finding("an error message must be one non-empty line, got: '" + msg + "'");
    return false;
  }
}

}  // namespace pf::fuzz
