// `rewardc --version`: the version, the build's options and the versions of
// the libraries this binary was built with or runs on.
#pragma once

#include <string>

namespace rewardc::cli {

// Several lines; the first is "rewardc X.Y.Z".
std::string VersionText();
// "X.Y.Z" alone (for machine-readable output such as SARIF).
std::string VersionNumber();

}  // namespace rewardc::cli
