#include "nn/tensor.h"

#include "common/error.h"

namespace pf::nn {

std::size_t TensorLayout::Add(const std::string& name, std::vector<std::int64_t> shape, bool align) {
  if (Find(name) >= 0) throw Error("nn: tensor '" + name + "' registered twice");
  std::size_t size = 1;
  for (auto d : shape) {
    if (d <= 0) throw Error("nn: tensor '" + name + "' has a non-positive dimension");
    size *= static_cast<std::size_t>(d);
  }
  constexpr std::size_t kAlign = 16;  // elements; 64 bytes for float
  const std::size_t offset = align ? (total_ + kAlign - 1) / kAlign * kAlign : total_;
  tensors_.push_back({name, std::move(shape), offset, size});
  total_ = offset + size;
  return offset;
}

int TensorLayout::Find(const std::string& name) const {
  for (std::size_t i = 0; i < tensors_.size(); ++i)
    if (tensors_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::string ShapeString(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

}  // namespace pf::nn
