// Files of a design session: atomic writes and whole-file reads.
//
// Consumes: paths and bytes. Produces: files that are either absent or
// complete. A write goes to a temporary file in the same folder, is flushed
// to disk (fsync), and is renamed over the target; the folder is synced too,
// so after a crash (even kill -9 or a power cut) a reader finds the old file,
// the new one, or none, never a partial one. Errors are returned as messages.
#pragma once

#include <optional>
#include <string>

namespace rewardc::design {

// Writes data to path atomically. Returns an error message, empty on success.
std::string WriteFileAtomic(const std::string& path, const std::string& data);

// The whole file, or nullopt when it cannot be read (then *error says why,
// when error is not null).
std::optional<std::string> ReadFile(const std::string& path, std::string* error = nullptr);

// Whether path names a regular file.
bool FileExists(const std::string& path);

// Whether a leftover temporary file of WriteFileAtomic is named so (for
// clean-up and tests): "<name>.tmp.<pid>".
bool IsTemporaryName(const std::string& file_name);

}  // namespace rewardc::design
