// The policy file: the trained actor alone, in the safetensors layout, so a
// Python user can read it with numpy alone:
//
//   bytes 0..7   N, the JSON header's length (unsigned 64-bit little-endian)
//   bytes 8..8+N the JSON header: for every tensor
//                  "name": {"dtype": "F32", "shape": [...], "data_offsets": [b, e]}
//                and "__metadata__": {string: string}
//   the rest     the tensors' raw little-endian float32 bytes, row-major,
//                at [b, e) relative to the end of the header
//
// Tensor names are the actor's PyTorch-style state_dict names ("fc1.weight",
// "bn1.running_mean", "steer.out.bias", ...). The metadata holds
//   "format": "pathfollow-policy", "version": "1",
//   "settings": JSON of the actor settings, the observation scaling and the
//               vehicle limits it was trained with,
//   "config": the resolved TOML config of the training run.
// Reading checks everything (sizes, offsets, dtypes, shapes, names; no two
// tensors share bytes; no key appears twice in any JSON object; every weight
// is finite; the settings' integers are integral and in range and the
// observation scalings positive floats) and reports a corrupt or mismatched
// file as a one-line pf::Error naming the file and the key or tensor
// (docs/reliability.md).
//
// Reading it in Python:
//   n = int.from_bytes(b[:8], "little"); h = json.loads(b[8:8+n])
//   w = np.frombuffer(b[8+n+o0 : 8+n+o1], "<f4").reshape(shape)
#pragma once

#include <map>
#include <string>
#include <vector>

#include "nn/tensor.h"

namespace pf {

struct TensorFile {
  std::vector<nn::Tensor> tensors;
  std::map<std::string, std::string> metadata;

  const nn::Tensor* Find(const std::string& name) const;
};

// Serialises to the safetensors layout (tensors in the given order).
std::string EncodeSafetensors(const TensorFile& f);
// Parses; `where` names the source in errors.
TensorFile DecodeSafetensors(const std::string& bytes, const std::string& where);

void SaveTensorFile(const TensorFile& f, const std::string& path);  // atomic
TensorFile LoadTensorFile(const std::string& path);

}  // namespace pf
