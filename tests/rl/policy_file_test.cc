#include "rl/policy_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace rewardc::rl {
namespace {

Policy MakePolicy(bool shared) {
  base::Rng rng(11);
  Policy p;
  p.model = ActorCritic(3, 2,
                        NetworkConfig{.hidden = {8, 4},
                                      .activation = shared ? Activation::kElu : Activation::kTanh,
                                      .shared = shared,
                                      .initial_log_std = -0.5f});
  p.model.Initialize(rng);
  for (float& w : p.model.params()) w += static_cast<float>(0.1 * rng.Normal());
  p.obs_normalizer = RunningNormalizer(3);
  p.obs_normalizer.SetState({1.0, -2.0, 0.5}, {4.0, 0.25, 1.0}, 1234.0, 1e-8, 5.0);
  p.value_normalizer = RunningNormalizer(1);
  p.value_normalizer.SetState({-30.0}, {100.0}, 99.0, 1e-8, 5.0);
  return p;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / name).string();
}

TEST(PolicyFileTest, RoundTripKeepsEverything) {
  for (bool shared : {false, true}) {
    const Policy saved = MakePolicy(shared);
    const std::string path = TempPath(shared ? "rl_shared.policy" : "rl_separate.policy");
    ASSERT_TRUE(SavePolicy(saved, path));
    const base::Expected<Policy> read = LoadPolicy(path);
    ASSERT_TRUE(read) << read.error();
    const Policy& loaded = *read;
    EXPECT_EQ(loaded.model.params(), saved.model.params());
    EXPECT_EQ(loaded.model.config().hidden, saved.model.config().hidden);
    EXPECT_EQ(loaded.model.config().activation, saved.model.config().activation);
    EXPECT_EQ(loaded.model.config().shared, shared);
    EXPECT_EQ(loaded.obs_normalizer.mean(), saved.obs_normalizer.mean());
    EXPECT_EQ(loaded.obs_normalizer.var(), saved.obs_normalizer.var());
    EXPECT_EQ(loaded.value_normalizer.mean(), saved.value_normalizer.mean());

    // the loaded policy acts exactly like the saved one
    const std::vector<float> obs = {0.1f, 0.2f, 0.3f, -1.0f, 2.0f, 0.0f};
    std::vector<float> a1(4), a2(4), v1(2), v2(2);
    ActScratch s1, s2;
    Act(saved, obs, 2, a1, s1);
    Act(loaded, obs, 2, a2, s2);
    EXPECT_EQ(a1, a2);
    Value(saved, obs, 2, v1, s1);
    Value(loaded, obs, 2, v2, s2);
    EXPECT_EQ(v1, v2);
    std::filesystem::remove(path);
  }
}

TEST(PolicyFileTest, CrcMatchesTheStandardCheckValue) {
  const std::string text = "123456789";
  EXPECT_EQ(Crc32({reinterpret_cast<const uint8_t*>(text.data()), text.size()}), 0xCBF43926u);
}

TEST(PolicyFileTest, EveryTruncationIsDetected) {
  const std::vector<uint8_t> bytes = SerializePolicy(MakePolicy(false));
  for (size_t len = 0; len < bytes.size(); ++len) {
    const base::Expected<Policy> out = DeserializePolicy(std::span(bytes).first(len));
    ASSERT_FALSE(out) << "length " << len;
    if (len >= 12) {
      EXPECT_NE(out.error().find("truncated"), std::string::npos) << out.error();
    }
  }
}

TEST(PolicyFileTest, CorruptBytesAreDetected) {
  const std::vector<uint8_t> bytes = SerializePolicy(MakePolicy(true));
  // flip one bit in every byte position in turn (after the magic)
  for (size_t i = 8; i < bytes.size(); ++i) {
    std::vector<uint8_t> bad = bytes;
    bad[i] ^= 0x10;
    EXPECT_FALSE(DeserializePolicy(bad)) << "byte " << i;
  }
  // a flipped weight is reported as a checksum failure
  std::vector<uint8_t> bad = bytes;
  bad[bytes.size() - 10] ^= 0x01;
  EXPECT_NE(DeserializePolicy(bad).error().find("checksum"), std::string::npos);
}

TEST(PolicyFileTest, BadMagicVersionAndMissingFile) {
  std::vector<uint8_t> bytes = SerializePolicy(MakePolicy(false));
  std::vector<uint8_t> bad_magic = bytes;
  bad_magic[0] = 'X';
  EXPECT_NE(DeserializePolicy(bad_magic).error().find("magic"), std::string::npos);
  std::vector<uint8_t> bad_version = bytes;
  bad_version[8] = 7;
  EXPECT_NE(DeserializePolicy(bad_version).error().find("version 7"), std::string::npos);
  const base::Expected<Policy> missing = LoadPolicy(TempPath("no_such_dir/none.policy"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("no such file"), std::string::npos) << missing.error();
}

}  // namespace
}  // namespace rewardc::rl
