#include "rl/ppo.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <vector>

#include "base/thread_pool.h"
#include "rl/adam.h"
#include "rl/gae.h"
#include "rl/policy.h"
#include "rl/ppo_loss.h"

namespace rewardc::rl {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Episode bookkeeping over one stretch of training (an iteration, or the
// report window).
struct EpisodeTally {
  int64_t episodes = 0;
  double return_sum = 0.0;
  double length_sum = 0.0;
  std::vector<double> component_sums;  // (C) each component summed over those episodes
};

}  // namespace

base::Status ValidatePpoConfig(const PpoConfig& c, int num_envs) {
  if (c.total_steps < 1) return base::Status::Error("`total_steps` must be at least 1");
  if (c.rollout_steps < 1) return base::Status::Error("`rollout_steps` must be at least 1");
  if (!(c.reward_scale > 0.0) || !std::isfinite(c.reward_scale)) {
    return base::Status::Error("`reward_scale` must be a positive number");
  }
  if (!(c.gamma >= 0.0 && c.gamma <= 1.0)) return base::Status::Error("`gamma` must be in [0, 1]");
  if (!(c.lambda >= 0.0 && c.lambda <= 1.0))
    return base::Status::Error("`lambda` must be in [0, 1]");
  if (c.learning_epochs < 1) return base::Status::Error("`learning_epochs` must be at least 1");
  if (c.mini_batches < 1) return base::Status::Error("`mini_batches` must be at least 1");
  if (!(c.learning_rate > 0.0)) return base::Status::Error("`learning_rate` must be positive");
  if (!(c.ratio_clip > 0.0)) return base::Status::Error("`ratio_clip` must be positive");
  if (c.clip_values && !(c.value_clip > 0.0))
    return base::Status::Error("`value_clip` must be positive");
  if (!(c.value_loss_scale >= 0.0))
    return base::Status::Error("`value_loss_scale` must be non-negative");
  if (!(c.entropy_loss_scale >= 0.0))
    return base::Status::Error("`entropy_loss_scale` must be non-negative");
  if (!(c.grad_norm_clip >= 0.0))
    return base::Status::Error("`grad_norm_clip` must be non-negative (0 = off)");
  if (!(c.kl_early_stop >= 0.0))
    return base::Status::Error("`kl_early_stop` must be non-negative (0 = off)");
  if (c.kl_adaptive_lr) {
    if (!(c.kl_threshold > 0.0)) return base::Status::Error("`kl_threshold` must be positive");
    if (!(c.kl_factor > 1.0)) return base::Status::Error("`kl_factor` must be greater than 1");
    if (!(c.lr_factor > 1.0)) return base::Status::Error("`lr_factor` must be greater than 1");
    if (!(c.min_lr > 0.0 && c.min_lr <= c.max_lr)) {
      return base::Status::Error("`min_lr` must be positive and at most `max_lr`");
    }
  }
  if (c.network.hidden.empty() && c.network.shared) {
    return base::Status::Error("a shared network needs at least one hidden layer");
  }
  for (int h : c.network.hidden) {
    if (h < 1) return base::Status::Error("hidden layer widths must be at least 1");
  }
  if (c.network.activation == Activation::kIdentity) {
    return base::Status::Error("the hidden activation must be tanh, elu or relu");
  }
  if (c.num_threads < 1) return base::Status::Error("`num_threads` must be at least 1");
  if (c.grad_chunk_size < 1) return base::Status::Error("`grad_chunk_size` must be at least 1");
  if (!(c.report_fraction > 0.0 && c.report_fraction <= 1.0)) {
    return base::Status::Error("`report_fraction` must be in (0, 1]");
  }
  if (num_envs > 0) {
    const int64_t batch = static_cast<int64_t>(c.rollout_steps) * num_envs;
    if (batch % c.mini_batches != 0) {
      return base::Status::Error(fmt::format(
          "`mini_batches` ({}) must divide rollout_steps x num_envs ({})", c.mini_batches, batch));
    }
  }
  return base::Status::Ok();
}

double AnnealFactor(const PpoConfig& config, int iteration, int iterations) {
  if (!config.anneal_lr || iterations < 1) return 1.0;
  return 1.0 - static_cast<double>(iteration) / iterations;
}

base::Expected<TrainResult> Train(sim::VecEnv& env, runtime::RewardFunction& reward,
                                  const PpoConfig& config, base::Rng& rng,
                                  const ProgressCallback& progress) {
  if (base::Status valid = ValidatePpoConfig(config, env.num_envs()); !valid) {
    return base::Unexpected(valid.message());
  }
  if (env.act_dim() > kMaxLossActDim) {
    return base::Unexpected(
        fmt::format("action dimension {} exceeds the supported {}", env.act_dim(), kMaxLossActDim));
  }
  TrainResult result;
  const Clock::time_point start = Clock::now();

  const int num_envs = env.num_envs();                // N
  const int steps = config.rollout_steps;             // T
  const int obs_dim = env.obs_dim();                  // D
  const int act_dim = env.act_dim();                  // A
  const int batch = steps * num_envs;                 // samples per rollout
  const int minibatch = batch / config.mini_batches;  // M
  const int iterations = static_cast<int>((config.total_steps + batch - 1) / batch);
  const std::vector<std::string>& component_names = reward.component_names();
  const int num_components = static_cast<int>(component_names.size());

  // --- model, normalisers, optimiser -------------------------------------
  Policy& policy = result.policy;
  policy.model = ActorCritic(obs_dim, act_dim, config.network);
  policy.model.Initialize(rng);
  policy.normalize_observations = config.normalize_observations;
  policy.obs_normalizer = RunningNormalizer(obs_dim);
  policy.normalize_values = config.normalize_values;
  policy.value_normalizer = RunningNormalizer(1);
  ActorCritic& model = policy.model;
  const size_t num_params = model.num_params();
  Adam adam(num_params, AdamOptions{.learning_rate = config.learning_rate});

  // --- rollout buffers, (T x N) samples stored step-major: sample t * N + e
  Matrix obs_buf(obs_dim, batch);          // normalised observations acted on
  Matrix act_buf(act_dim, batch);          // sampled actions, before the env clamps them
  std::vector<float> log_prob_buf(batch);  // log π_old(a|s)
  std::vector<float> value_buf(batch);     // V(s) in (scaled) reward units
  std::vector<float> reward_buf(batch);    // scaled rewards
  std::vector<uint8_t> terminated_buf(batch);
  std::vector<uint8_t> truncated_buf(batch);
  std::vector<float> final_value_buf(batch, 0.0f);  // V(final obs) of timed-out episodes
  std::vector<float> advantage_buf(batch);
  std::vector<float> return_buf(batch);
  std::vector<float> old_value_target(batch);  // value_buf in value-head units
  std::vector<float> return_target(batch);     // return_buf in value-head units
  std::vector<float> last_values(num_envs);    // V after the last step
  Matrix step_obs(obs_dim, num_envs);          // scratch for bootstrap observations
  std::vector<double> step_rewards(num_envs);  // (N)
  std::vector<double> step_components(static_cast<size_t>(num_components) * num_envs);  // (C x N)
  ActorCriticWorkspace rollout_ws;
  rollout_ws.Resize(model, num_envs);
  std::vector<float> std_dev(act_dim);  // σ per action dim, fixed during a rollout
  std::vector<float> z(act_dim);        // standardised noise of one env's action
  float sum_log_std = 0.0f;

  // --- update buffers ------------------------------------------------------
  std::vector<int> order(batch);      // shuffled sample indices
  Matrix mb_obs(obs_dim, minibatch);  // gathered minibatch
  Matrix mb_act(act_dim, minibatch);
  std::vector<float> mb_log_prob(minibatch);
  std::vector<float> mb_advantage(minibatch);
  std::vector<float> mb_old_value(minibatch);
  std::vector<float> mb_return(minibatch);
  // the minibatch is cut into fixed chunks; each has its own scratch and gradient
  const int num_chunks = (minibatch + config.grad_chunk_size - 1) / config.grad_chunk_size;
  struct Chunk {
    int begin = 0;  // first sample within the minibatch
    int size = 0;
    ActorCriticWorkspace ws;
    Matrix d_mean;      // (A x size)
    Matrix d_value;     // (1 x size)
    ParamVector grads;  // (num_params)
    LossStats stats;
  };
  std::vector<Chunk> chunks(num_chunks);
  for (int k = 0; k < num_chunks; ++k) {
    Chunk& c = chunks[k];
    c.begin = k * config.grad_chunk_size;
    c.size = std::min(config.grad_chunk_size, minibatch - c.begin);
    c.ws.Resize(model, c.size);
    c.d_mean.resize(act_dim, c.size);
    c.d_value.resize(1, c.size);
    c.grads.assign(num_params, 0.0f);
  }
  ParamVector grads(num_params);  // summed minibatch gradient
  base::ThreadPool pool(std::min(config.num_threads, num_chunks));
  const LossSettings loss_settings{
      .ratio_clip = static_cast<float>(config.ratio_clip),
      .clip_values = config.clip_values,
      .value_clip = static_cast<float>(config.value_clip),
      .value_loss_scale = static_cast<float>(config.value_loss_scale),
      .entropy_loss_scale = static_cast<float>(config.entropy_loss_scale),
      .minibatch_size = minibatch,
  };

  // --- episode statistics ---------------------------------------------------
  std::vector<double> episode_return(num_envs, 0.0);  // raw (unscaled) reward so far
  std::vector<int> episode_length(num_envs, 0);
  std::vector<double> episode_components(static_cast<size_t>(num_components) * num_envs,
                                         0.0);  // (C x N) each component summed so far
  const int report_from =
      iterations - std::max(1, static_cast<int>(std::lround(config.report_fraction * iterations)));
  EpisodeTally report_tally;
  report_tally.component_sums.assign(num_components, 0.0);
  std::vector<double> report_components(num_components, 0.0);
  int report_rows = 0;
  LearningCurve& curve = result.curve;
  curve.component_names = component_names;
  double last_reward = std::nan("");
  double last_length = std::nan("");
  std::vector<double> last_components(num_components, std::nan(""));
  TrainSummary& summary = result.summary;
  TrainTimings& timings = summary.timings;

  env.Reset(rng.NextU64());
  int64_t step_count = 0;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    EpisodeTally tally;
    tally.component_sums.assign(num_components, 0.0);
    std::vector<double> component_sums(num_components, 0.0);

    // ===== rollout ==========================================================
    sum_log_std = 0.0f;
    for (int j = 0; j < act_dim; ++j) {
      std_dev[j] = std::exp(model.log_std(j));
      sum_log_std += model.log_std(j);
    }
    for (int t = 0; t < steps; ++t) {
      Clock::time_point phase = Clock::now();
      const size_t first = static_cast<size_t>(t) * num_envs;  // sample index of env 0
      // observe (statistics first, so the stored inputs are those the update sees), act
      const std::span<const float> raw_obs = env.policy_obs();
      if (config.normalize_observations) policy.obs_normalizer.Update(raw_obs, num_envs);
      ForwardObservations(policy, raw_obs, num_envs, obs_buf.middleCols(first, num_envs),
                          rollout_ws);
      // a = mean + σ z
      const Matrix& mean = rollout_ws.mean();
      for (int e = 0; e < num_envs; ++e) {
        for (int j = 0; j < act_dim; ++j) {
          z[j] = static_cast<float>(rng.Normal());
          act_buf(j, first + e) = mean(j, e) + std_dev[j] * z[j];
        }
        log_prob_buf[first + e] = GaussianLogProb(z, sum_log_std);
        value_buf[first + e] = ValueFromHead(policy, rollout_ws.value()(0, e));
      }
      timings.forward += Seconds(phase);

      // step
      phase = Clock::now();
      env.Step({act_buf.data() + first * act_dim, static_cast<size_t>(num_envs) * act_dim});
      timings.env_step += Seconds(phase);

      // reward on the whole batch
      phase = Clock::now();
      reward.Evaluate(env.observables(), step_rewards, step_components);
      timings.reward += Seconds(phase);

      const std::span<const uint8_t> terminated = env.terminated();
      const std::span<const uint8_t> truncated = env.truncated();
      bool any_timeout = false;
      for (int e = 0; e < num_envs; ++e) {
        double r = step_rewards[e];
        if (!std::isfinite(r)) {
          r = 0.0;
          ++summary.nonfinite_rewards;
        }
        reward_buf[first + e] = static_cast<float>(r * config.reward_scale);
        terminated_buf[first + e] = terminated[e];
        truncated_buf[first + e] = truncated[e];
        any_timeout |= truncated[e] && !terminated[e];
        episode_return[e] += r;
        episode_length[e] += 1;
        if (terminated[e] || truncated[e]) {
          tally.episodes += 1;
          tally.return_sum += episode_return[e];
          tally.length_sum += episode_length[e];
          episode_return[e] = 0.0;
          episode_length[e] = 0;
        }
      }
      for (int c = 0; c < num_components; ++c) {
        for (int e = 0; e < num_envs; ++e) {
          const size_t k = static_cast<size_t>(c) * num_envs + e;
          const double v = step_components[k];
          if (std::isfinite(v)) {
            component_sums[c] += v;
            episode_components[k] += v;
          }
          if (terminated[e] || truncated[e]) {
            tally.component_sums[c] += episode_components[k];
            episode_components[k] = 0.0;
          }
        }
      }

      // time-outs bootstrap from the value of the observation they stopped at
      if (any_timeout) {
        phase = Clock::now();
        ForwardObservations(policy, env.policy_obs(), num_envs, step_obs, rollout_ws);
        for (int e = 0; e < num_envs; ++e) {
          if (truncated[e] && !terminated[e]) {
            final_value_buf[first + e] = ValueFromHead(policy, rollout_ws.value()(0, e));
          }
        }
        timings.forward += Seconds(phase);
      }

      phase = Clock::now();
      env.ResetDone();
      timings.env_step += Seconds(phase);
    }
    step_count += batch;

    // value of where the rollout stopped
    Clock::time_point phase = Clock::now();
    ForwardObservations(policy, env.policy_obs(), num_envs, step_obs, rollout_ws);
    for (int e = 0; e < num_envs; ++e) {
      last_values[e] = ValueFromHead(policy, rollout_ws.value()(0, e));
    }
    timings.forward += Seconds(phase);

    // ===== advantages ======================================================
    phase = Clock::now();
    ComputeGae(GaeInputs{.steps = steps,
                         .envs = num_envs,
                         .gamma = static_cast<float>(config.gamma),
                         .lambda = static_cast<float>(config.lambda),
                         .rewards = reward_buf,
                         .values = value_buf,
                         .terminated = terminated_buf,
                         .truncated = truncated_buf,
                         .final_values = final_value_buf,
                         .last_values = last_values},
               advantage_buf, return_buf);
    // value targets in the units the value head predicts
    if (config.normalize_values) {
      policy.value_normalizer.Update(std::span<const float>(return_buf), batch);
      for (int i = 0; i < batch; ++i) {
        old_value_target[i] = policy.value_normalizer.Normalize(value_buf[i]);
        return_target[i] = policy.value_normalizer.Normalize(return_buf[i]);
      }
    } else {
      old_value_target = value_buf;
      return_target = return_buf;
    }
    // advantages to zero mean, unit (unbiased) standard deviation over the rollout
    {
      double sum = 0.0;
      for (float a : advantage_buf) sum += a;
      const double mean = sum / batch;
      double sq = 0.0;
      for (float a : advantage_buf) sq += (a - mean) * (a - mean);
      const double std_dev_adv = batch > 1 ? std::sqrt(sq / (batch - 1)) : 0.0;
      for (float& a : advantage_buf) a = static_cast<float>((a - mean) / (std_dev_adv + 1e-8));
    }

    // ===== update ==========================================================
    const double anneal = AnnealFactor(config, iteration, iterations);
    const double kl_target = config.kl_threshold * anneal;  // exactly kl_threshold unannealed
    if (config.anneal_lr && !config.kl_adaptive_lr) {
      adam.set_learning_rate(config.learning_rate * anneal);
    }
    double policy_loss_sum = 0.0, value_loss_sum = 0.0, kl_sum = 0.0, clipped_sum = 0.0;
    int minibatches_done = 0;
    for (int epoch = 0; epoch < config.learning_epochs; ++epoch) {
      std::iota(order.begin(), order.end(), 0);
      for (int i = batch - 1; i > 0; --i) {
        std::swap(order[i], order[rng.Below(static_cast<uint64_t>(i) + 1)]);
      }
      double epoch_kl = 0.0;
      int epoch_minibatches = 0;
      for (int b = 0; b < config.mini_batches; ++b) {
        // gather
        for (int i = 0; i < minibatch; ++i) {
          const int s = order[static_cast<size_t>(b) * minibatch + i];
          mb_obs.col(i) = obs_buf.col(s);
          mb_act.col(i) = act_buf.col(s);
          mb_log_prob[i] = log_prob_buf[s];
          mb_advantage[i] = advantage_buf[s];
          mb_old_value[i] = old_value_target[s];
          mb_return[i] = return_target[s];
        }
        // per-chunk gradients, in parallel; each chunk writes only its own slot
        pool.ParallelFor(num_chunks, [&](int first, int last) {
          for (int k = first; k < last; ++k) {
            Chunk& c = chunks[k];
            std::fill(c.grads.begin(), c.grads.end(), 0.0f);
            const LossChunk chunk{
                .obs = mb_obs.middleCols(c.begin, c.size),
                .actions = mb_act.middleCols(c.begin, c.size),
                .old_log_prob = std::span<const float>(mb_log_prob).subspan(c.begin, c.size),
                .advantages = std::span<const float>(mb_advantage).subspan(c.begin, c.size),
                .old_values = std::span<const float>(mb_old_value).subspan(c.begin, c.size),
                .returns = std::span<const float>(mb_return).subspan(c.begin, c.size),
            };
            c.stats = AddLossGradient(model, chunk, loss_settings, c.ws, c.d_mean, c.d_value,
                                      c.grads.data());
          }
        });
        // sum in chunk order, so the result does not depend on the threads
        LossStats stats;
        std::copy(chunks[0].grads.begin(), chunks[0].grads.end(), grads.begin());
        for (int k = 0; k < num_chunks; ++k) {
          if (k > 0) {
            const ParamVector& g = chunks[k].grads;
            for (size_t p = 0; p < num_params; ++p) grads[p] += g[p];
          }
          stats.policy_loss += chunks[k].stats.policy_loss;
          stats.value_loss += chunks[k].stats.value_loss;
          stats.kl += chunks[k].stats.kl;
          stats.clipped += chunks[k].stats.clipped;
        }
        epoch_kl += stats.kl;
        epoch_minibatches += 1;
        // skrl checks the KL before stepping and stops the epoch above the limit
        if (config.kl_early_stop > 0.0 && stats.kl > config.kl_early_stop) break;

        double norm_sq = 0.0;
        for (float g : grads) norm_sq += static_cast<double>(g) * g;
        if (!std::isfinite(norm_sq)) {
          ++summary.skipped_updates;
          continue;
        }
        const double norm = std::sqrt(norm_sq);
        if (config.grad_norm_clip > 0.0 && norm > config.grad_norm_clip) {
          // torch's clip_grad_norm_: scale by max / (norm + 1e-6)
          const float scale = static_cast<float>(config.grad_norm_clip / (norm + 1e-6));
          for (float& g : grads) g *= scale;
        }
        adam.Step(model.params(), grads);
        policy_loss_sum += stats.policy_loss;
        value_loss_sum += stats.value_loss;
        kl_sum += stats.kl;
        clipped_sum += stats.clipped;
        minibatches_done += 1;
      }
      // skrl KLAdaptiveRL, once per epoch on the mean KL of its minibatches
      if (config.kl_adaptive_lr && epoch_minibatches > 0) {
        const double kl = epoch_kl / epoch_minibatches;
        double lr = adam.learning_rate();
        if (kl > kl_target * config.kl_factor) {
          lr = std::max(lr / config.lr_factor, config.min_lr);
        } else if (kl < kl_target / config.kl_factor) {
          lr = std::min(lr * config.lr_factor, config.max_lr);
        }
        adam.set_learning_rate(lr);
      }
    }
    timings.update += Seconds(phase);

    // ===== report ==========================================================
    CurveRow row;
    row.step = step_count;
    row.episodes = tally.episodes;
    if (tally.episodes > 0) {
      last_reward = tally.return_sum / tally.episodes;
      last_length = tally.length_sum / tally.episodes;
      for (int c = 0; c < num_components; ++c) {
        last_components[c] = tally.component_sums[c] / tally.episodes;
      }
    }
    row.episode_reward = last_reward;
    row.episode_length = last_length;
    row.components.resize(num_components);
    for (int c = 0; c < num_components; ++c) row.components[c] = component_sums[c] / batch;
    row.episode_components = last_components;
    curve.rows.push_back(row);
    if (iteration >= report_from) {
      report_tally.episodes += tally.episodes;
      report_tally.return_sum += tally.return_sum;
      report_tally.length_sum += tally.length_sum;
      for (int c = 0; c < num_components; ++c) {
        report_components[c] += row.components[c];
        report_tally.component_sums[c] += tally.component_sums[c];
      }
      report_rows += 1;
    }
    summary.episodes += tally.episodes;

    if (progress) {
      const double done = std::max(minibatches_done, 1);
      progress(TrainProgress{.iteration = iteration + 1,
                             .iterations = iterations,
                             .step = step_count,
                             .total_steps = static_cast<int64_t>(iterations) * batch,
                             .episode_reward = row.episode_reward,
                             .episode_length = row.episode_length,
                             .learning_rate = adam.learning_rate(),
                             .policy_loss = policy_loss_sum / done,
                             .value_loss = value_loss_sum / done,
                             .kl = kl_sum / done,
                             .clip_fraction = clipped_sum / (done * minibatch),
                             .elapsed_seconds = Seconds(start),
                             .policy = &policy});
    }
  }

  // --- summary ----------------------------------------------------------------
  summary.total_steps = step_count;
  summary.iterations = iterations;
  if (report_tally.episodes > 0) {
    summary.mean_episode_reward = report_tally.return_sum / report_tally.episodes;
    summary.mean_episode_length = report_tally.length_sum / report_tally.episodes;
  } else {
    // episodes longer than the report window: fall back to the latest curve values
    summary.mean_episode_reward = last_reward;
    summary.mean_episode_length = last_length;
  }
  summary.component_names = component_names;
  summary.component_means.resize(num_components);
  summary.component_episode_means.resize(num_components);
  for (int c = 0; c < num_components; ++c) {
    summary.component_means[c] = report_components[c] / std::max(report_rows, 1);
    summary.component_episode_means[c] =
        report_tally.episodes > 0 ? report_tally.component_sums[c] / report_tally.episodes
                                  : last_components[c];
  }
  summary.checkpoints = SelectCheckpoints(curve);  // the caller redoes it with its evaluations
  const Convergence convergence = DetectConvergence(curve, config.convergence);
  summary.converged = convergence.converged;
  summary.converged_step = convergence.step;
  summary.final_learning_rate = adam.learning_rate();
  summary.wall_time_seconds = Seconds(start);
  summary.steps_per_second =
      summary.wall_time_seconds > 0.0 ? step_count / summary.wall_time_seconds : 0.0;
  summary.message =
      fmt::format("trained for {} steps; final episode reward {:.4g}{}", step_count,
                  convergence.final_value, summary.converged ? ", converged" : ", not converged");
  return result;
}

}  // namespace rewardc::rl
