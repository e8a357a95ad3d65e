// Random reward programs for the differential test: typed, so every program
// is valid by construction (a diagnostic error on one is a generator bug or a
// compiler bug, never an expected outcome).
//
// Consumes: a task's observables and a seeded generator. Produces: numpy-style
// reward source text over those observables, exercising arithmetic (including
// ** // %), comparisons and chains, and/or/not, conditional expressions,
// if/elif/else with assignments in the branches, early returns, unrolled
// loops with x[i], tuple unpacking, the common numpy and Python builtins,
// np.stack / np.concatenate of per-env scalars and vectors, and
// `return total, {...}` or a bare sum of named terms.
//
// Two options widen the language exercised. `matrices`: per-env matrices
// (np.stack of vectors as rows or columns), their rows, columns and numbers,
// reductions along either axis, and index lists (`v[[0, 2]]`, `m[[1, 0]]`).
// `torch`: the program is written as batched torch code, the way Isaac Gym
// rewards are: `import torch`, often `@torch.jit.script`, `x[:, k]`
// components, `torch.*` calls with `dim=-1`, torch.stack / torch.cat,
// torch.clamp and torch.clip with one bound None, `.unsqueeze(-1)` /
// `.squeeze(-1)`, torch.where instead of Python's branches and `and`/`or`,
// and sometimes `return reward, reset` with a termination flag.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "tasks/task_spec.h"

namespace rewardc::compiler::testing {

struct RandomProgramOptions {
  int statements = 8;              // top-level statements before the final return
  int max_depth = 3;               // expression nesting
  bool allow_early_return = true;  // numpy style only: torch code has no per-env branches
  bool matrices = false;
  bool torch = false;
};

// One program over task's observables; the same (task, seed) gives the same text.
std::string RandomProgram(const tasks::TaskSpec& task, uint64_t seed,
                          const RandomProgramOptions& options = {});

}  // namespace rewardc::compiler::testing
