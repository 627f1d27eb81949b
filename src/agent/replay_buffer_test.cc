#include "agent/replay_buffer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/safetensors.h"

namespace pf {
namespace {

// Transition number k has obs = k + 0.01 i, action = -k, reward = k,
// next_obs = k + 0.5, done = k odd.
void AddNumbered(ReplayBuffer& rb, int k) {
  std::vector<float> obs(rb.obs_dim()), next(rb.obs_dim()), act(rb.action_dim(), -float(k));
  for (int i = 0; i < rb.obs_dim(); ++i) obs[i] = k + 0.01f * i, next[i] = k + 0.5f;
  rb.Add(obs.data(), act.data(), float(k), next.data(), k % 2 == 1);
}

TEST(ReplayBuffer, StoresRowsWithFieldViews) {
  ReplayBuffer rb(10, 3, 2);
  EXPECT_EQ(rb.row_size(), 3 + 2 + 1 + 3 + 1);
  AddNumbered(rb, 4);
  AddNumbered(rb, 5);
  ASSERT_EQ(rb.size(), 2u);
  EXPECT_FLOAT_EQ(rb.obs()(1, 2), 5.02f);
  EXPECT_EQ(rb.action()(0, 1), -4.0f);
  EXPECT_EQ(rb.reward()(1, 0), 5.0f);
  EXPECT_EQ(rb.next_obs()(0, 0), 4.5f);
  EXPECT_EQ(rb.done()(0, 0), 0.0f);
  EXPECT_EQ(rb.done()(1, 0), 1.0f);
}

TEST(ReplayBuffer, RingOverwritesOldest) {
  ReplayBuffer rb(4, 2, 2);
  for (int k = 0; k < 6; ++k) AddNumbered(rb, k);
  EXPECT_EQ(rb.size(), 4u);
  EXPECT_TRUE(rb.full());
  EXPECT_EQ(rb.next_index(), 2u);
  // Rows 0 and 1 now hold transitions 4 and 5; rows 2, 3 still 2, 3.
  EXPECT_EQ(rb.reward()(0, 0), 4.0f);
  EXPECT_EQ(rb.reward()(1, 0), 5.0f);
  EXPECT_EQ(rb.reward()(2, 0), 2.0f);
  EXPECT_EQ(rb.reward()(3, 0), 3.0f);
}

TEST(ReplayBuffer, SamplingIsUniformAndConsistent) {
  const int cap = 10;
  ReplayBuffer rb(cap, 3, 2);
  for (int k = 0; k < cap; ++k) AddNumbered(rb, k);
  ReplayBatch batch(3, 2, 50);
  Rng rng(7);
  std::vector<int> counts(cap, 0);
  const int rounds = 2000;
  for (int r = 0; r < rounds; ++r) {
    rb.Sample(rng, 50, &batch);
    ASSERT_EQ(batch.size, 50);
    for (int j = 0; j < 50; ++j) {
      const int k = static_cast<int>(batch.reward(0, j));
      ASSERT_GE(k, 0);
      ASSERT_LT(k, cap);
      ++counts[k];
      // Every field of a column comes from the same transition.
      ASSERT_FLOAT_EQ(batch.obs(1, j), k + 0.01f);
      ASSERT_EQ(batch.action(1, j), -float(k));
      ASSERT_EQ(batch.next_obs(2, j), k + 0.5f);
      ASSERT_EQ(batch.done(0, j), k % 2 == 1 ? 1.0f : 0.0f);
    }
  }
  // Chi-square with 9 degrees of freedom: 27.9 is the 0.999 quantile.
  const double expected = rounds * 50.0 / cap;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 27.9);
}

TEST(ReplayBuffer, SamplingIsReproducibleAndUsesBelow) {
  ReplayBuffer rb(100, 2, 2);
  for (int k = 0; k < 37; ++k) AddNumbered(rb, k);
  ReplayBatch a(2, 2, 8), b(2, 2, 8);
  Rng r1(3), r2(3), r3(3);
  rb.Sample(r1, 8, &a);
  rb.Sample(r2, 8, &b);
  EXPECT_EQ(a.reward, b.reward);
  for (int j = 0; j < 8; ++j) EXPECT_EQ(a.reward(0, j), float(r3.Below(37)));
  EXPECT_EQ(r1.state(), r3.state());
}

// The buffer's checkpoint tensors as a file's bytes.
std::string Saved(const ReplayBuffer& rb) {
  SafetensorsBuilder b;
  rb.AddTo(&b, "replay/");
  return b.Encode();
}

void LoadSaved(const std::string& bytes, ReplayBuffer* rb) {
  rb->LoadFrom(ParseRawSafetensors(bytes, "saved"), "replay/", "saved");
}

TEST(ReplayBuffer, SaveLoadRoundTrip) {
  for (int added : {0, 3, 9}) {  // empty, partly filled, and wrapped
    ReplayBuffer rb(5, 4, 2);
    for (int k = 0; k < added; ++k) AddNumbered(rb, k);
    const std::string saved = Saved(rb);
    ReplayBuffer back(5, 4, 2);
    AddNumbered(back, 99);
    LoadSaved(saved, &back);
    EXPECT_EQ(back.size(), rb.size());
    EXPECT_EQ(back.next_index(), rb.next_index());
    EXPECT_EQ(Eigen::MatrixXf(back.obs()), Eigen::MatrixXf(rb.obs()));
    EXPECT_EQ(Eigen::MatrixXf(back.done()), Eigen::MatrixXf(rb.done()));
    // Both continue identically.
    AddNumbered(rb, 50);
    AddNumbered(back, 50);
    EXPECT_EQ(Eigen::MatrixXf(back.reward()), Eigen::MatrixXf(rb.reward()));
  }
}

void ExpectLoadRefused(const std::string& bytes, ReplayBuffer* rb, const std::string& needle) {
  try {
    LoadSaved(bytes, rb);
    ADD_FAILURE() << "loaded: " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
  EXPECT_EQ(rb->size(), 0u) << "a refused load leaves the buffer empty";
}

TEST(ReplayBuffer, LoadRejectsMismatchAndGarbage) {
  ReplayBuffer rb(5, 4, 2);
  AddNumbered(rb, 1);
  const std::string saved = Saved(rb);
  ReplayBuffer other_capacity(6, 4, 2);
  ExpectLoadRefused(saved, &other_capacity, "'replay/capacity' is 5; this run's buffer has 6");
  ReplayBuffer other_row(5, 3, 2);
  ExpectLoadRefused(saved, &other_row, "'replay/transitions' is not F32 [size, 10]");
  EXPECT_THROW(LoadSaved("not a buffer at all", &rb), Error);
  EXPECT_THROW(LoadSaved(saved.substr(0, saved.size() - 3), &rb), Error);
  // A NaN in a stored transition, and a done flag of 0.5.
  for (float bad : {std::nanf(""), 0.5f}) {
    std::string edited = saved;
    const RawTensorFile parsed = ParseRawSafetensors(edited, "saved");
    const RawTensor* rows = parsed.Find("replay/transitions");
    ASSERT_NE(rows, nullptr);
    const std::size_t done_at = static_cast<std::size_t>(rows->bytes.data() - edited.data()) + 4 * (rb.row_size() - 1);
    std::memcpy(&edited[done_at], &bad, 4);
    ReplayBuffer target(5, 4, 2);
    ExpectLoadRefused(edited, &target, "transition 0 holds a non-finite value or a done flag");
  }
}

TEST(ReplayBuffer, RejectsNonFiniteAndEmptySampling) {
  ReplayBuffer rb(5, 2, 2);
  ReplayBatch batch(2, 2, 4);
  Rng rng(1);
  EXPECT_THROW(rb.Sample(rng, 4, &batch), Error);
  float obs[2] = {0, std::numeric_limits<float>::quiet_NaN()}, act[2] = {0, 0};
  EXPECT_THROW(rb.Add(obs, act, 0, act, false), Error);
  obs[1] = 0;
  rb.Add(obs, act, 0, act, false);
  EXPECT_THROW(rb.Sample(rng, 5, &batch), Error);  // more than the batch holds
  EXPECT_THROW(ReplayBuffer(0, 2, 2), Error);
}

}  // namespace
}  // namespace pf
