// Observation layout: the named observables a reward reads, stored for a batch
// of environments in structure-of-arrays form.
//
// Consumes: a list of (name, dim) fields. Produces: offsets into one buffer.
// Shared by sim/ (which writes observables) and the compiled reward programs
// (which read them). Knows nothing of parsing or simulation.
//
// Memory order. Field f with dimension d occupies a contiguous block of
// d * n doubles starting at offset(f) * n. Inside the block the layout is
// component-major: component k of env e is at block[k * n + e], so a torch
// style access `x[:, k]` is one contiguous run of n values.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rewardc::runtime {

// One named observable.
struct ObsField {
  std::string name;  // as the task declares it, e.g. "copter_pos"
  int dim = 1;       // number of components (3 for a position, 4 for a quaternion)
  int offset = 0;    // first component's index in the per-env component list
};

// The fields of a task, in declaration order, and their offsets.
class ObsLayout {
 public:
  ObsLayout() = default;
  // Appends a field; returns its index. Names must be unique.
  int Add(std::string name, int dim);

  const std::vector<ObsField>& fields() const { return fields_; }
  // Number of components per environment, summed over fields.
  int total_dim() const { return total_dim_; }
  // Index of the field with this name, if any.
  std::optional<int> Find(std::string_view name) const;

 private:
  std::vector<ObsField> fields_;
  int total_dim_ = 0;
};

// Observables of n environments: total_dim * n doubles, see the memory order above.
class ObsBatch {
 public:
  ObsBatch() = default;
  ObsBatch(const ObsLayout* layout, int n);

  const ObsLayout& layout() const { return *layout_; }
  int size() const { return n_; }

  // Component k of field f: n contiguous values (n).
  std::span<double> Component(int field, int k);
  std::span<const double> Component(int field, int k) const;
  // The whole block of field f: dim * n values, component-major.
  std::span<double> Field(int field);
  std::span<const double> Field(int field) const;

  // Reads/writes one env's field as a dense vector of dim values.
  void SetEnv(int field, int env, std::span<const double> values);
  void GetEnv(int field, int env, std::span<double> out) const;

  std::vector<double>& data() { return data_; }
  const std::vector<double>& data() const { return data_; }

 private:
  const ObsLayout* layout_ = nullptr;
  int n_ = 0;
  std::vector<double> data_;  // (total_dim x n)
};

}  // namespace rewardc::runtime
