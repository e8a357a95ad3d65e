// Files: atomic writes and whole-file reads.
//
// Consumes: paths and bytes. Produces: files that are either absent or
// complete. A write goes to a temporary file in the same folder, is flushed
// to disk (fsync), and is renamed over the target; the folder is synced too,
// so after a crash (even kill -9 or a power cut) a reader finds the old file,
// the new one, or none, never a partial one. Every command and the design
// loop write their files this way.
#pragma once

#include <string>

#include "base/status.h"

namespace rewardc::base {

// Writes data to path atomically.
Status WriteFileAtomic(const std::string& path, const std::string& data);

// The whole file; an error names the file and the reason (no such file, a
// folder, no permission).
Expected<std::string> ReadFile(const std::string& path);

// Whether path names a regular file.
bool FileExists(const std::string& path);

// Whether a leftover temporary file of WriteFileAtomic is named so (for
// clean-up and tests): "<name>.tmp.<pid>".
bool IsTemporaryName(const std::string& file_name);

}  // namespace rewardc::base
