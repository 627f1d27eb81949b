#include "nn/policy.h"

#include <algorithm>

#include "common/error.h"

namespace pf::nn {

template <typename T>
std::vector<Tensor> ToTensors(const Network<T>& net) {
  std::vector<Tensor> out;
  for (const auto& v : net.Tensors()) {
    Tensor t{v.name, v.shape, std::vector<float>(v.size)};
    std::transform(v.data, v.data + v.size, t.data.begin(), [](T x) { return static_cast<float>(x); });
    out.push_back(std::move(t));
  }
  return out;
}

template <typename T>
void LoadTensors(const std::vector<Tensor>& tensors, Network<T>* net) {
  auto views = net->Tensors();
  for (const auto& t : tensors) {
    auto it = std::find_if(views.begin(), views.end(), [&](const auto& v) { return v.name == t.name; });
    if (it == views.end()) throw Error("policy: unexpected tensor '" + t.name + "' for this architecture");
    if (it->shape != t.shape || t.data.size() != it->size)
      throw Error("policy: tensor '" + t.name + "' has shape " + ShapeString(t.shape) + ", expected " +
                  ShapeString(it->shape));
  }
  for (const auto& v : views) {
    auto it = std::find_if(tensors.begin(), tensors.end(), [&](const Tensor& t) { return t.name == v.name; });
    if (it == tensors.end()) throw Error("policy: missing tensor '" + v.name + "'");
    std::transform(it->data.begin(), it->data.end(), v.data, [](float x) { return static_cast<T>(x); });
  }
}

ActorSettings InferActorSettings(const std::vector<Tensor>& tensors) {
  auto find = [&](const std::string& name) -> const Tensor* {
    for (const auto& t : tensors)
      if (t.name == name) return &t;
    return nullptr;
  };
  const Tensor* fc1 = find("fc1.weight");
  const Tensor* head = find("steer.fc.weight");
  if (!fc1 || fc1->shape.size() != 2) throw Error("policy: missing or non-2-D tensor 'fc1.weight'");
  if (!head || head->shape.size() != 2) throw Error("policy: missing or non-2-D tensor 'steer.fc.weight'");
  ActorSettings s;
  s.hidden = static_cast<int>(fc1->shape[0]);
  s.obs_dim = static_cast<int>(fc1->shape[1]);
  s.head_hidden = static_cast<int>(head->shape[0]);
  s.batch_norm = find("bn1.weight") != nullptr;
  return s;
}

Policy::Policy(const std::vector<Tensor>& tensors)
    : actor_(std::make_unique<Actor<float>>(InferActorSettings(tensors), 1)) {
  LoadTensors(tensors, actor_.get());
}

void Policy::Act(const float* obs, float* action) {
  actor_->Forward(Eigen::Map<const Mat<float>>(obs, actor_->settings().obs_dim, 1), BnMode::kEval);
  action[0] = actor_->output(1)(0, 0);
  action[1] = actor_->output(1)(1, 0);
}

template std::vector<Tensor> ToTensors(const Network<float>&);
template std::vector<Tensor> ToTensors(const Network<double>&);
template void LoadTensors(const std::vector<Tensor>&, Network<float>*);
template void LoadTensors(const std::vector<Tensor>&, Network<double>*);

}  // namespace pf::nn
