// Fuzz harness: a training checkpoint, through VerifyCheckpoint, which runs
// every check `pathfollow train --resume` makes before it uses or writes
// anything (train/trainer.h). The run's config.toml is the one the seed
// checkpoints were written with (checkpoint_config.h), so inputs that keep
// the framing reach the checks of every field.
//
// Most mutations of a checkpoint only break its CRC-32. Under libFuzzer a
// custom mutator therefore, three times in four, mutates the input and then
// writes its checksum again with the real code (SealCheckpoint), so the
// fuzzer works on the checks behind the checksum; the plain mutations cover
// the checksum itself.
#include <cstdint>
#include <cstring>
#include <string>

#include "train/checkpoint.h"
#include "train/trainer.h"
#include "checkpoint_config.h"
#include "common/io.h"
#include "fuzz_support.h"

namespace {

const std::string& RunDir() {
  static const std::string dir = [] {
    const std::string d = pf::fuzz::ScratchDir() + "/run";
    pf::MakeDirs(d);
    pf::fuzz::WriteScratchFile("run/config.toml", pf::ConfigToToml(pf::fuzz::CheckpointRunConfig()));
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  static const Config cfg = fuzz::CheckpointRunConfig();
  const std::string& dir = RunDir();
  fuzz::WriteScratchFile("run/checkpoint.safetensors", data, size);
  fuzz::Accepts([&] { VerifyCheckpoint(cfg, dir); });
  return 0;
}

#ifdef PATHFOLLOW_LIBFUZZER
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned int seed) {
  const std::size_t n = LLVMFuzzerMutate(data, size, max_size);
  if (seed % 4 == 0) return n;
  std::string bytes(reinterpret_cast<const char*>(data), n);
  try {
    pf::SealCheckpoint(&bytes);
  } catch (const pf::Error&) {
    return n;  // no checksum entry left to fill
  }
  std::memcpy(data, bytes.data(), n);  // sealing changes 8 digits, never the size
  return n;
}
#endif
