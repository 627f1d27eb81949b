// A task cut into two fixed parts (docs/algorithms.md, "Two cores"). The
// networks' split passes (nn/networks.h) are written as a sequence of such
// tasks; who runs the parts is the implementation's business: WorkerTeam
// (common/worker_team.h) runs them on two threads, InOrderParts on the
// caller's thread one after the other. Which part computes which numbers is
// fixed by the code alone, never by timing, so both give the same bits.
#pragma once

#include <type_traits>

namespace pf::nn {

class TwoParts {
 public:
  static constexpr int kParts = 2;
  virtual ~TwoParts() = default;

  // Calls task(0) and task(1) and returns when both have returned; the two
  // parts must write disjoint memory.
  template <typename Task>
  void Run(Task&& task) {
    using Plain = std::remove_reference_t<Task>;
    RunParts(&CallPart<Plain>, const_cast<void*>(static_cast<const void*>(&task)));
  }

 protected:
  using PartFn = void (*)(void* task, int part);
  virtual void RunParts(PartFn fn, void* task) = 0;

 private:
  template <typename Task>
  static void CallPart(void* task, int part) {
    (*static_cast<Task*>(task))(part);
  }
};

// Both parts on the calling thread, part 0 first.
class InOrderParts final : public TwoParts {
 protected:
  void RunParts(PartFn fn, void* task) override {
    fn(task, 0);
    fn(task, 1);
  }
};

// [begin, end) of part `part` of 0 .. size - 1 cut in two at a multiple of
// `grain` (part 0 gets the rounded-up half), so that SIMD packets never
// straddle the cut.
struct PartRange {
  long begin = 0, end = 0;
  long size() const { return end - begin; }
};
inline PartRange SplitRange(long size, int part, long grain = 16) {
  long cut = (size / 2 + grain - 1) / grain * grain;
  if (cut > size) cut = size;
  return part == 0 ? PartRange{0, cut} : PartRange{cut, size};
}

}  // namespace pf::nn
