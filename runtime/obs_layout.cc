#include "runtime/obs_layout.h"

#include <cassert>
#include <utility>

namespace rewardc::runtime {

int ObsLayout::Add(std::string name, int dim) {
  assert(dim >= 1 && "an observable has at least one component");
  assert(!Find(name) && "observable names are unique within a layout");
  fields_.push_back(ObsField{std::move(name), dim, total_dim_});
  total_dim_ += dim;
  return static_cast<int>(fields_.size()) - 1;
}

std::optional<int> ObsLayout::Find(std::string_view name) const {
  for (size_t i = 0; i < fields_.size(); ++i) {
    if (fields_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

ObsBatch::ObsBatch(const ObsLayout* layout, int n)
    : layout_(layout), n_(n), data_(static_cast<size_t>(layout->total_dim()) * n, 0.0) {}

std::span<double> ObsBatch::Component(int field, int k) {
  const ObsField& f = layout_->fields()[field];
  assert(k >= 0 && k < f.dim && "component index within the field's dimension");
  return {data_.data() + static_cast<size_t>(f.offset + k) * n_, static_cast<size_t>(n_)};
}

std::span<const double> ObsBatch::Component(int field, int k) const {
  const ObsField& f = layout_->fields()[field];
  assert(k >= 0 && k < f.dim && "component index within the field's dimension");
  return {data_.data() + static_cast<size_t>(f.offset + k) * n_, static_cast<size_t>(n_)};
}

std::span<double> ObsBatch::Field(int field) {
  const ObsField& f = layout_->fields()[field];
  return {data_.data() + static_cast<size_t>(f.offset) * n_, static_cast<size_t>(f.dim) * n_};
}

std::span<const double> ObsBatch::Field(int field) const {
  const ObsField& f = layout_->fields()[field];
  return {data_.data() + static_cast<size_t>(f.offset) * n_, static_cast<size_t>(f.dim) * n_};
}

void ObsBatch::SetEnv(int field, int env, std::span<const double> values) {
  const ObsField& f = layout_->fields()[field];
  assert(static_cast<int>(values.size()) == f.dim && "one value per component");
  for (int k = 0; k < f.dim; ++k) data_[static_cast<size_t>(f.offset + k) * n_ + env] = values[k];
}

void ObsBatch::GetEnv(int field, int env, std::span<double> out) const {
  const ObsField& f = layout_->fields()[field];
  assert(static_cast<int>(out.size()) == f.dim && "one value per component");
  for (int k = 0; k < f.dim; ++k) out[k] = data_[static_cast<size_t>(f.offset + k) * n_ + env];
}

}  // namespace rewardc::runtime
