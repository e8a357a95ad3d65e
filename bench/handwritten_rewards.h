// The nine tasks' manual rewards (tasks/<robot>/<task>_manual.py), written
// by hand in C++: the training reward of bench/quadcopter_train and the
// "hand-written C++" baseline that compiled rewards are measured against.
//
// Consumes: an ObsLayout that declares the observables the reward reads.
// Produces: RewardFunctions that evaluate a whole ObsBatch per call, one
// tight loop over the envs per reward; each returns the same components, in
// the same order and with the same signs, as its Python file.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "runtime/obs_layout.h"
#include "runtime/reward.h"

namespace rewardc::bench {

// The manual reward of a task id ("quadcopter/hovering"), reading its
// observables from layout; an error when the task has no hand-written reward
// or the layout lacks an observable it reads, or declares it with another
// dimension.
base::Expected<std::unique_ptr<runtime::RewardFunction>> MakeHandwrittenReward(
    std::string_view task_id, const runtime::ObsLayout& layout);

// Task ids with a hand-written manual reward, sorted.
std::vector<std::string> HandwrittenRewardTaskIds();

}  // namespace rewardc::bench
