#include "rl/mlp.h"

#include <algorithm>
#include <cassert>
#include <utility>

namespace rewardc::rl {
namespace {

using ConstMap = Eigen::Map<const Matrix>;
using ConstVecMap = Eigen::Map<const Eigen::VectorXf>;
using Map = Eigen::Map<Matrix>;
using VecMap = Eigen::Map<Eigen::VectorXf>;

// Applies the activation in place.
void Activate(Activation activation, Matrix& z) {
  switch (activation) {
    case Activation::kTanh: z = z.array().tanh(); break;
    case Activation::kElu: z = (z.array() > 0.0f).select(z.array(), z.array().exp() - 1.0f); break;
    case Activation::kRelu: z = z.array().max(0.0f); break;
    case Activation::kIdentity: break;
  }
}

// delta *= f'(z), written in terms of the activated output h = f(z).
void MultiplyByDerivative(Activation activation, const Matrix& h, Eigen::Ref<Matrix> delta) {
  switch (activation) {
    case Activation::kTanh: delta.array() *= 1.0f - h.array().square(); break;
    case Activation::kElu:
      delta.array() *= (h.array() > 0.0f).select(1.0f, h.array() + 1.0f);
      break;
    case Activation::kRelu: delta.array() *= (h.array() > 0.0f).cast<float>(); break;
    case Activation::kIdentity: break;
  }
}

}  // namespace

std::string_view ActivationName(Activation activation) {
  switch (activation) {
    case Activation::kTanh: return "tanh";
    case Activation::kElu: return "elu";
    case Activation::kRelu: return "relu";
    case Activation::kIdentity: return "identity";
  }
  return "?";
}

std::optional<Activation> ParseActivation(std::string_view name) {
  for (Activation a :
       {Activation::kTanh, Activation::kElu, Activation::kRelu, Activation::kIdentity}) {
    if (ActivationName(a) == name) return a;
  }
  return std::nullopt;
}

Mlp::Mlp(int in, std::span<const int> widths, Activation hidden, Activation last, size_t* offset)
    : in_(in) {
  int width = in;
  for (size_t i = 0; i < widths.size(); ++i) {
    DenseLayer layer;
    layer.in = width;
    layer.out = widths[i];
    layer.weight_offset = *offset;
    layer.bias_offset = *offset + static_cast<size_t>(layer.in) * layer.out;
    layer.activation = i + 1 == widths.size() ? last : hidden;
    *offset = layer.bias_offset + layer.out;
    layers_.push_back(layer);
    width = layer.out;
  }
}

void MlpWorkspace::Resize(const Mlp& mlp, int batch) {
  out.resize(mlp.layers().size());
  int widest = 1;
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].resize(mlp.layers()[i].out, batch);
    widest = std::max(widest, mlp.layers()[i].out);
  }
  delta.resize(widest, batch);
  delta_prev.resize(widest, batch);
}

void MlpForward(const Mlp& mlp, const float* params, const MatrixRef& x, MlpWorkspace& ws) {
  const auto& layers = mlp.layers();
  for (size_t i = 0; i < layers.size(); ++i) {
    const DenseLayer& l = layers[i];
    ConstMap w(params + l.weight_offset, l.out, l.in);
    ConstVecMap b(params + l.bias_offset, l.out);
    Matrix& z = ws.out[i];
    assert(z.cols() == x.cols() && "workspace sized for this batch");
    // the bias first, then the product added onto it: one pass over z fewer
    // than zeroing, multiplying and adding the bias (the same sums)
    z.colwise() = b;
    if (i == 0) {
      z.noalias() += w * x;
    } else {
      z.noalias() += w * ws.out[i - 1];
    }
    Activate(l.activation, z);
  }
}

void MlpBackward(const Mlp& mlp, const float* params, const MatrixRef& x, MlpWorkspace& ws,
                 const MatrixRef& d_out, float* grads, Matrix* d_in) {
  const auto& layers = mlp.layers();
  // two buffers of the widest layer's height take turns as "this layer" and
  // "the layer before", so nothing is allocated here
  Matrix* current = &ws.delta;
  Matrix* previous = &ws.delta_prev;
  current->topRows(d_out.rows()) = d_out;
  for (size_t k = layers.size(); k-- > 0;) {
    const DenseLayer& l = layers[k];
    auto delta = current->topRows(l.out);
    // from the gradient of the output to the gradient of the pre-activation
    MultiplyByDerivative(l.activation, ws.out[k], delta);
    Map dw(grads + l.weight_offset, l.out, l.in);
    VecMap db(grads + l.bias_offset, l.out);
    if (k == 0) {
      dw.noalias() += delta * x.transpose();
    } else {
      dw.noalias() += delta * ws.out[k - 1].transpose();
    }
    db.noalias() += delta.rowwise().sum();
    ConstMap w(params + l.weight_offset, l.out, l.in);
    if (k > 0) {
      previous->topRows(l.in).noalias() = w.transpose() * delta;
      std::swap(current, previous);
    } else if (d_in != nullptr) {
      d_in->noalias() = w.transpose() * delta;
    }
  }
}

}  // namespace rewardc::rl
