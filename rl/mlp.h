// Dense multi-layer perceptrons over a flat float32 parameter vector, with a
// hand-written backward pass.
//
// Consumes: a batch of inputs, one column per sample (in x B). Produces: each
// layer's activated output (out x B) in a workspace, and on the way back the
// parameter gradients (accumulated into a flat vector laid out like the
// parameters) and optionally the gradient with respect to the input.
//
// Layout of one layer in the flat vector: the weight matrix W (out x in,
// column-major) followed by the bias b (out). An Mlp only stores offsets;
// the numbers live in whichever vector is passed in, so the same Mlp serves
// parameters, gradients and Adam moments alike.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rewardc::rl {

using Matrix = Eigen::MatrixXf;              // columns are samples
using MatrixRef = Eigen::Ref<const Matrix>;  // a view of contiguous columns

// A flat vector of parameters or gradients, aligned like Eigen's own
// matrices. Eigen splits some products into vector instructions (fused
// multiply-adds) and a scalar remainder according to where the data lies in
// memory, and the two round differently; with the start of every such
// vector at the same alignment the same inputs give the same bits, whichever
// heap address the vector got.
using ParamVector = std::vector<float, Eigen::aligned_allocator<float>>;

enum class Activation {
  kTanh,      // tanh(x)
  kElu,       // x for x > 0, exp(x) - 1 otherwise (alpha = 1)
  kRelu,      // max(x, 0)
  kIdentity,  // x, for output layers
};

std::string_view ActivationName(Activation activation);
std::optional<Activation> ParseActivation(std::string_view name);

struct DenseLayer {
  int in = 0;                // input width
  int out = 0;               // output width
  size_t weight_offset = 0;  // first element of W (out x in) in the flat vector
  size_t bias_offset = 0;    // first element of b (out)
  Activation activation = Activation::kIdentity;
};

class Mlp {
 public:
  Mlp() = default;
  // Layers in -> widths[0] -> ... -> widths.back(). Hidden layers use
  // `hidden`, the last one `last`. Offsets start at *offset, which advances.
  Mlp(int in, std::span<const int> widths, Activation hidden, Activation last, size_t* offset);

  const std::vector<DenseLayer>& layers() const { return layers_; }
  bool empty() const { return layers_.empty(); }
  int in() const { return in_; }
  int out() const { return layers_.empty() ? in_ : layers_.back().out; }

 private:
  int in_ = 0;
  std::vector<DenseLayer> layers_;
};

// Per-batch scratch memory; sized by Resize once per batch width.
struct MlpWorkspace {
  std::vector<Matrix> out;  // per layer: activated output (layer.out x B)
  Matrix delta;             // gradient flowing back (widest layer x B)
  Matrix delta_prev;        // the same, one layer earlier

  void Resize(const Mlp& mlp, int batch);
};

// Forward pass: fills ws.out. ws must be sized for x.cols().
void MlpForward(const Mlp& mlp, const float* params, const MatrixRef& x, MlpWorkspace& ws);

// Backward pass after MlpForward on the same x. d_out (mlp.out() x B) is the
// loss gradient with respect to the last output. Adds the parameter
// gradients into grads; writes d_in (mlp.in() x B) when it is not null.
void MlpBackward(const Mlp& mlp, const float* params, const MatrixRef& x, MlpWorkspace& ws,
                 const MatrixRef& d_out, float* grads, Matrix* d_in);

}  // namespace rewardc::rl
