// Storage of a network's numbers: named tensors packed into flat arrays.
//
// A network registers each of its tensors (name and PyTorch shape) in a
// TensorLayout, then allocates one flat array for the values (and one for the
// gradients) of the whole layout. Layers hold pointers into those arrays, so
// Adam, Polyak averaging and save/load are single loops over flat memory, and
// a tensor's bytes are exactly PyTorch's (weights `[out, in]`, row-major).
// Every tensor starts on a 64-byte boundary (offsets padded to 16 floats);
// the padding stays zero and is harmless to Adam and Polyak.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pf::nn {

// Column-major (features x batch): column j is sample j, so a dense layer is
// one GEMM (out x in) * (in x batch).
template <typename T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
template <typename T>
using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using MatRef = Eigen::Ref<Mat<T>>;
template <typename T>
using CMatRef = Eigen::Ref<const Mat<T>>;
// The first n columns of a const Mat (what leftCols(n) returns).
template <typename T>
using ConstCols = Eigen::Block<const Mat<T>, Eigen::Dynamic, Eigen::Dynamic, true>;
// A weight in PyTorch layout: out x in, row-major.
template <typename T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using RowMatMap = Eigen::Map<RowMat<T>>;
template <typename T>
using VecMap = Eigen::Map<Vec<T>>;

struct TensorInfo {
  std::string name;
  std::vector<std::int64_t> shape;  // PyTorch shape, e.g. {out, in}
  std::size_t offset = 0;           // into the flat array
  std::size_t size = 0;             // product of shape
};

class TensorLayout {
 public:
  // Registers a tensor; returns its offset. Offsets are 16-element aligned
  // unless `align` is false: then the tensor directly follows the previous
  // one, so that the two can be used as one stacked matrix.
  std::size_t Add(const std::string& name, std::vector<std::int64_t> shape, bool align = true);
  const std::vector<TensorInfo>& tensors() const { return tensors_; }
  // Flat size incl. padding, rounded up to 16 elements.
  std::size_t total() const { return (total_ + 15) / 16 * 16; }
  // Index of the tensor called `name`, or -1.
  int Find(const std::string& name) const;

 private:
  std::vector<TensorInfo> tensors_;
  std::size_t total_ = 0;
};

// A named view of one tensor inside some flat array.
template <typename T>
struct TensorView {
  std::string name;
  std::vector<std::int64_t> shape;
  T* data = nullptr;
  std::size_t size = 0;
};

// An owned float tensor: what a policy file holds.
struct Tensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;  // row-major
};

// Views of every tensor of `layout` inside `base` (which has layout.total()
// elements), with `prefix` prepended to each name.
template <typename T>
std::vector<TensorView<T>> Views(const TensorLayout& layout, T* base, const std::string& prefix = "") {
  std::vector<TensorView<T>> out;
  out.reserve(layout.tensors().size());
  for (const auto& t : layout.tensors()) out.push_back({prefix + t.name, t.shape, base + t.offset, t.size});
  return out;
}

std::string ShapeString(const std::vector<std::int64_t>& shape);

}  // namespace pf::nn
