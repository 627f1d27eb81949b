// The replay driver: in builds without libFuzzer (the normal GCC build, the
// sanitizer build) each harness links this main instead, which runs every
// file of the folders and files it is given through LLVMFuzzerTestOneInput,
// in name order. ctest replays each harness's seed corpus and its kept
// regressions (tests/fuzz/regressions/<harness>/) this way, so an input that
// once crashed a loader fails the suite if it crashes again.
//
//   fuzz_<harness> DIR_OR_FILE...
//
// Exit status 0 when every input was handled; a finding aborts, and the
// last input named on stderr is the one that caused it. A missing folder is an error
// (a misconfigured test must not pass by replaying nothing).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace {

// Inputs are regular files; names starting with '.' and README files are
// not inputs.
bool IsInput(const std::filesystem::path& p) {
  const std::string name = p.filename().string();
  return std::filesystem::is_regular_file(p) && !name.empty() && name[0] != '.' && name.rfind("README", 0) != 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (IsInput(e.path())) inputs.push_back(e.path());
    } else if (IsInput(p)) {
      inputs.push_back(p);
    } else {
      std::fprintf(stderr, "%s: %s: no such file or folder\n", argv[0], argv[i]);
      return 2;
    }
  }
  std::sort(inputs.begin(), inputs.end());
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  for (const fs::path& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Named before it runs, so the last name on stderr is the input of a
    // crash, whichever way the process ends.
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", p.c_str(), bytes.size());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replayed %zu inputs\n", inputs.size());
  return 0;
}
