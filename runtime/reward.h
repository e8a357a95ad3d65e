// The interface every batched reward implements: compiled programs (compiler/
// lowers into runtime/), and hand-written rewards in tests and benchmarks.
//
// Consumes: an ObsBatch of n environments. Produces: n rewards and, for each
// named component, n per-env values.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "runtime/obs_layout.h"

namespace rewardc::runtime {

class RewardFunction {
 public:
  virtual ~RewardFunction() = default;

  // Names of the reward's components (may be empty).
  virtual const std::vector<std::string>& component_names() const = 0;

  // Evaluates the reward for every env of obs.
  //   rewards:    (n)                       the total reward per env
  //   components: (num_components x n) or empty: component c of env e at [c * n + e]
  virtual void Evaluate(const ObsBatch& obs, std::span<double> rewards,
                        std::span<double> components) = 0;
};

}  // namespace rewardc::runtime
