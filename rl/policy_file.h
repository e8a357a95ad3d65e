// Policy files: a versioned, checksummed binary form of a Policy.
//
// Layout (little-endian; u32/u64 unsigned integers, f32/f64 IEEE floats):
//   magic "RWDCPOLY" (8 bytes), u32 version (= kPolicyFileVersion)
//   u32 obs_dim, u32 act_dim, u32 activation (ActivationName order),
//   u32 shared, u32 num_hidden, u32 hidden[num_hidden]
//   u32 normalize_observations, f64 eps, f64 clip, f64 count,
//       f64 mean[obs_dim], f64 var[obs_dim]
//   u32 normalize_values, f64 eps, f64 clip, f64 count, f64 mean, f64 var
//   u64 num_params, f32 params[num_params]   (the flat vector, see actor_critic.h)
//   u32 CRC-32 (IEEE, as zlib) of every byte before it
// Errors (unreadable, truncated, corrupt, unsupported version) are returned
// as messages, never thrown.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "base/status.h"
#include "rl/policy.h"

namespace rewardc::rl {

inline constexpr uint32_t kPolicyFileVersion = 1;

// CRC-32 with the IEEE polynomial (0xEDB88320 reflected), as zlib's crc32.
uint32_t Crc32(std::span<const uint8_t> bytes);

std::vector<uint8_t> SerializePolicy(const Policy& policy);
// The policy in bytes, or why they are not one (bad magic, version,
// truncation, checksum).
base::Expected<Policy> DeserializePolicy(std::span<const uint8_t> bytes);

base::Status SavePolicy(const Policy& policy, const std::string& path);
base::Expected<Policy> LoadPolicy(const std::string& path);

}  // namespace rewardc::rl
