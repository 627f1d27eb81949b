// Fuzz harness: a training checkpoint, through VerifyCheckpoint, which runs
// every check `pathfollow train --resume` makes before it uses or writes
// anything (agent/trainer.h). The run's config.toml is the one the seed
// checkpoints were written with (checkpoint_config.h), so inputs that keep
// the framing reach the checks of every field.
//
// Most mutations of a checkpoint only break a CRC-32. Under libFuzzer a
// custom mutator therefore mutates, three times in four, the contents of
// one section of a well-framed input and frames it again with the real
// framing code (CheckpointSections / FrameCheckpoint), so the fuzzer works on
// the decoders behind the checksums; the plain mutations cover the framing.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "agent/trainer.h"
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
  fuzz::WriteScratchFile("run/checkpoint.bin", data, size);
  fuzz::Accepts([&] { VerifyCheckpoint(cfg, dir); });
  return 0;
}

#ifdef PATHFOLLOW_LIBFUZZER
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned int seed) {
  if (seed % 4 == 0) return LLVMFuzzerMutate(data, size, max_size);
  std::vector<std::string> sections;
  try {
    sections = pf::CheckpointSections(std::string(reinterpret_cast<const char*>(data), size), "input");
  } catch (const pf::Error&) {
    return LLVMFuzzerMutate(data, size, max_size);
  }
  std::string& s = sections[(seed / 4) % sections.size()];
  const std::size_t framing = size - s.size();
  if (framing >= max_size) return LLVMFuzzerMutate(data, size, max_size);
  const std::size_t room = max_size - framing;  // the most this section may grow to
  const std::size_t old_size = s.size();
  s.resize(std::max(old_size, std::min(room, old_size + 64)));
  s.resize(LLVMFuzzerMutate(reinterpret_cast<std::uint8_t*>(s.data()), std::min(old_size, room), s.size()));
  const std::string framed = pf::FrameCheckpoint(sections);
  if (framed.size() > max_size) return LLVMFuzzerMutate(data, size, max_size);
  std::memcpy(data, framed.data(), framed.size());
  return framed.size();
}
#endif
