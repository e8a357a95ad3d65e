#include "rl/policy_file.h"

#include <fmt/format.h>

#include <array>
#include <bit>
#include <cstring>

#include "base/files.h"

namespace rewardc::rl {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the policy file is written by copying little-endian values");

constexpr char kMagic[8] = {'R', 'W', 'D', 'C', 'P', 'O', 'L', 'Y'};
// Limits that no real policy reaches; a header beyond them is corrupt.
constexpr uint32_t kMaxDim = 1u << 20;
constexpr uint32_t kMaxHidden = 64;

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

class Writer {
 public:
  template <typename T>
  void Put(T value) {
    const size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &value, sizeof(T));
  }
  template <typename T>
  void PutArray(const T* values, size_t n) {
    const size_t at = bytes.size();
    bytes.resize(at + n * sizeof(T));
    if (n > 0) std::memcpy(bytes.data() + at, values, n * sizeof(T));
  }
  std::vector<uint8_t> bytes;
};

// Reads values in order; any read past the end sets truncated and yields 0.
class Reader {
 public:
  explicit Reader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    T value{};
    if (pos_ + sizeof(T) > bytes_.size()) {
      truncated = true;
      pos_ = bytes_.size();
      return value;
    }
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  template <typename T>
  void GetArray(T* out, size_t n) {
    if (n > (bytes_.size() - pos_) / sizeof(T)) {
      truncated = true;
      pos_ = bytes_.size();
      return;
    }
    if (n > 0) std::memcpy(out, bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  size_t pos() const { return pos_; }
  bool truncated = false;

 private:
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
};

void PutNormalizer(Writer& w, const RunningNormalizer& n) {
  w.Put<double>(n.epsilon());
  w.Put<double>(n.clip());
  w.Put<double>(n.count());
  w.PutArray(n.mean().data(), n.mean().size());
  w.PutArray(n.var().data(), n.var().size());
}

void GetNormalizer(Reader& r, int dim, RunningNormalizer* n) {
  const double eps = r.Get<double>();
  const double clip = r.Get<double>();
  const double count = r.Get<double>();
  std::vector<double> mean(dim), var(dim);
  r.GetArray(mean.data(), mean.size());
  r.GetArray(var.data(), var.size());
  n->SetState(std::move(mean), std::move(var), count, eps, clip);
}

constexpr Activation kActivations[] = {Activation::kTanh, Activation::kElu, Activation::kRelu,
                                       Activation::kIdentity};

}  // namespace

uint32_t Crc32(std::span<const uint8_t> bytes) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : bytes) c = table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::vector<uint8_t> SerializePolicy(const Policy& policy) {
  const ActorCritic& m = policy.model;
  const NetworkConfig& net = m.config();
  Writer w;
  w.PutArray(kMagic, sizeof(kMagic));
  w.Put<uint32_t>(kPolicyFileVersion);
  w.Put<uint32_t>(m.obs_dim());
  w.Put<uint32_t>(m.act_dim());
  uint32_t activation = 0;
  for (uint32_t i = 0; i < std::size(kActivations); ++i) {
    if (kActivations[i] == net.activation) activation = i;
  }
  w.Put<uint32_t>(activation);
  w.Put<uint32_t>(net.shared ? 1 : 0);
  w.Put<uint32_t>(static_cast<uint32_t>(net.hidden.size()));
  for (int h : net.hidden) w.Put<uint32_t>(static_cast<uint32_t>(h));
  w.Put<uint32_t>(policy.normalize_observations ? 1 : 0);
  PutNormalizer(w, policy.obs_normalizer);
  w.Put<uint32_t>(policy.normalize_values ? 1 : 0);
  PutNormalizer(w, policy.value_normalizer);
  w.Put<uint64_t>(m.num_params());
  w.PutArray(m.params().data(), m.num_params());
  w.Put<uint32_t>(Crc32(w.bytes));
  return std::move(w.bytes);
}

base::Expected<Policy> DeserializePolicy(std::span<const uint8_t> bytes) {
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return base::Unexpected("not a policy file (bad magic)");
  }
  Reader r(bytes.subspan(sizeof(kMagic)));
  const uint32_t version = r.Get<uint32_t>();
  if (!r.truncated && version != kPolicyFileVersion) {
    return base::Unexpected(fmt::format("unsupported policy file version {} (this build reads {})",
                                        version, kPolicyFileVersion));
  }
  const uint32_t obs_dim = r.Get<uint32_t>();
  const uint32_t act_dim = r.Get<uint32_t>();
  const uint32_t activation = r.Get<uint32_t>();
  const uint32_t shared = r.Get<uint32_t>();
  const uint32_t num_hidden = r.Get<uint32_t>();
  const auto corrupt = [] { return std::string("policy file is corrupt (bad header)"); };
  if (r.truncated) return base::Unexpected("policy file is truncated (in the header)");
  if (obs_dim == 0 || obs_dim > kMaxDim || act_dim == 0 || act_dim > kMaxDim ||
      activation >= std::size(kActivations) || shared > 1 || num_hidden > kMaxHidden) {
    return base::Unexpected(corrupt());
  }
  NetworkConfig net;
  net.activation = kActivations[activation];
  net.shared = shared == 1;
  net.hidden.resize(num_hidden);
  for (int& h : net.hidden) {
    const uint32_t width = r.Get<uint32_t>();
    if (!r.truncated && (width == 0 || width > kMaxDim)) return base::Unexpected(corrupt());
    h = static_cast<int>(width);
  }
  if (r.truncated) return base::Unexpected("policy file is truncated (in the header)");
  if (net.shared && net.hidden.empty()) return base::Unexpected(corrupt());

  Policy policy;
  policy.model = ActorCritic(static_cast<int>(obs_dim), static_cast<int>(act_dim), net);
  policy.normalize_observations = r.Get<uint32_t>() == 1;
  GetNormalizer(r, static_cast<int>(obs_dim), &policy.obs_normalizer);
  policy.normalize_values = r.Get<uint32_t>() == 1;
  GetNormalizer(r, 1, &policy.value_normalizer);
  const uint64_t num_params = r.Get<uint64_t>();
  if (r.truncated)
    return base::Unexpected("policy file is truncated (in the normaliser statistics)");
  if (num_params != policy.model.num_params()) {
    return base::Unexpected(
        fmt::format("policy file is corrupt ({} parameters stored, the network has {})", num_params,
                    policy.model.num_params()));
  }
  r.GetArray(policy.model.params().data(), num_params);
  const size_t body_end = sizeof(kMagic) + r.pos();
  const uint32_t stored_crc = r.Get<uint32_t>();
  if (r.truncated) {
    return base::Unexpected(fmt::format("policy file is truncated ({} bytes, expected {})",
                                        bytes.size(), body_end + sizeof(uint32_t)));
  }
  if (sizeof(kMagic) + r.pos() != bytes.size()) {
    return base::Unexpected("policy file is corrupt (unexpected bytes after the checksum)");
  }
  if (Crc32(bytes.first(body_end)) != stored_crc) {
    return base::Unexpected("policy file is corrupt (checksum mismatch)");
  }
  return policy;
}

base::Status SavePolicy(const Policy& policy, const std::string& path) {
  const std::vector<uint8_t> bytes = SerializePolicy(policy);
  return base::WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

base::Expected<Policy> LoadPolicy(const std::string& path) {
  base::Expected<std::string> bytes = base::ReadFile(path);
  if (!bytes) return base::Unexpected(bytes.error());
  base::Expected<Policy> policy =
      DeserializePolicy(std::span(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size()));
  if (!policy) return base::Unexpected(fmt::format("`{}`: {}", path, policy.error()));
  return policy;
}

}  // namespace rewardc::rl
