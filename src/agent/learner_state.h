// A learner's whole state as tensors of a safetensors file (the checkpoint,
// docs/reliability.md): every state tensor as "<prefix><name>" (F32, or F64
// for the double learners of the reference tests, with its shape), and per
// optimiser "<prefix><optimiser>/step" (I64 [1], its step count) and
// "<prefix><optimiser>/lr" (F64 [1], its learning rate). The same code
// saves and loads every algorithm: the names come from the learner.
#pragma once

#include <string>

#include "agent/learner.h"
#include "common/safetensors.h"

namespace pf {

// Adds views of `learner`'s state to `out` (the learner must outlive
// out->Encode(); nothing is copied but the step counts and rates).
template <typename T>
void AddLearnerState(LearnerT<T>& learner, const std::string& prefix, SafetensorsBuilder* out);

// Loads what AddLearnerState wrote into a learner built with the same
// parameters, which then continues bit-identically. Checks every tensor's
// presence, dtype and size, every value (finite; Adam second moments >= 0;
// step counts in [0, 2^50]; learning rates > 0) and that no other tensor
// lies under `prefix`; throws pf::Error "<where>: ..." naming the tensor (the
// learner is then partly overwritten and must not be used).
template <typename T>
void LoadLearnerState(const RawTensorFile& f, const std::string& prefix, LearnerT<T>* learner,
                      const std::string& where);

// The state alone as a file's bytes, and back (a learner's save / load).
template <typename T>
std::string LearnerStateBytes(LearnerT<T>& learner);
template <typename T>
void LoadLearnerStateBytes(const std::string& bytes, LearnerT<T>* learner, const std::string& where);

}  // namespace pf
