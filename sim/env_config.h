// Reading a task's [env] section: the helpers every robot's ConfigFromSpec
// shares, so that all robots report a mis-fitting setting the same way.
//
// Consumes: a tasks::ValueMap (the [env] table). Produces: numbers, fixed-length
// lists and intervals written into a robot's config struct, and one message per
// problem ("env key `x` must be ..."), appended to an error list when one is given.
// A value that is absent or wrong leaves the default in place.
#pragma once

#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "tasks/task_spec.h"

namespace rewardc::sim {

// A range to draw from, [lo, hi] (lo == hi: a fixed value), or a region
// bound; Contains tests the open interval (lo, hi).
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  bool Contains(double x) const { return x > lo && x < hi; }
};

inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();

// Appends a message when errors is set.
void ReportEnvError(std::vector<std::string>* errors, std::string message);

// Reports every key of env that is not in known ("the <robot> env has no
// setting `k`"): a key nothing reads is most likely a misspelling.
void CheckKnownEnvKeys(const tasks::ValueMap& env, std::string_view robot,
                       std::initializer_list<std::string_view> known,
                       std::vector<std::string>* errors);

// A boolean (true / false); keeps *out when the key is absent or of another type.
void ReadBool(const tasks::ValueMap& env, const std::string& key, bool* out,
              std::vector<std::string>* errors);
// A number; keeps *out when the key is absent or of another type.
void ReadNumber(const tasks::ValueMap& env, const std::string& key, double* out,
                std::vector<std::string>* errors);
// A number that must be > 0 (a rate, a duration); keeps *out otherwise.
void ReadPositive(const tasks::ValueMap& env, const std::string& key, double* out,
                  std::vector<std::string>* errors);
// A number that must be >= 0 (a drag coefficient, a noise level); keeps *out otherwise.
void ReadNonNegative(const tasks::ValueMap& env, const std::string& key, double* out,
                     std::vector<std::string>* errors);
// A whole number in [lo, hi] (a count such as physics steps per control
// step); keeps *out when the key is absent or the value does not fit.
void ReadWholeNumber(const tasks::ValueMap& env, const std::string& key, int lo, int hi, int* out,
                     std::vector<std::string>* errors);
// A list of exactly n numbers into out[0..n).
void ReadList(const tasks::ValueMap& env, const std::string& key, int n, double* out,
              std::vector<std::string>* errors);
// [lo, hi] with lo <= hi.
void ReadInterval(const tasks::ValueMap& env, const std::string& key, Interval* out,
                  std::vector<std::string>* errors);

// One of two words: sets *is_second to whether the value is `second`; keeps
// it when the key is absent and reports any other value.
void ReadEitherOr(const tasks::ValueMap& env, const std::string& key, std::string_view first,
                  std::string_view second, bool* is_second, std::vector<std::string>* errors);

// Matches the task's declared observables against what a robot's env can
// fill: dim(name) is the number of components the env gives `name`, 0 when it
// has no such observable. Returns the names that fit, in declaration order,
// and reports the others.
std::vector<std::string> MatchObservables(const tasks::TaskSpec& spec, std::string_view robot,
                                          int (*dim)(std::string_view name),
                                          std::vector<std::string>* errors);
// The same for any list of declarations (e.g. a task's evaluation-only signals).
std::vector<std::string> MatchObservables(const std::vector<tasks::Observable>& declared,
                                          std::string_view robot, int (*dim)(std::string_view name),
                                          std::vector<std::string>* errors);

}  // namespace rewardc::sim
