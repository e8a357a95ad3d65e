// The JSON file a benchmark writes beside its table, written atomically
// (base::WriteFileAtomic): an interrupted or failed write leaves the old
// file or none, never half of one.
#pragma once

#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/files.h"

namespace rewardc::bench {

// Writes doc, indented, to path; on failure says why on stderr under the
// benchmark's name and returns false.
inline bool WriteJson(const std::string& bench, const std::string& path,
                      const nlohmann::json& doc) {
  const base::Status written = base::WriteFileAtomic(path, doc.dump(2) + "\n");
  if (!written.ok()) fmt::print(stderr, "{}: {}\n", bench, written.message());
  return written.ok();
}

}  // namespace rewardc::bench
