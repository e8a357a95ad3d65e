#include "cli/version.h"

#include <filesystem>
#include <system_error>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "compiler/parse.h"
#include "dist/dist.h"
#include "llm/http.h"
#include "runtime/native.h"
#include "sim/ode.h"
#include "tuner/nlopt_search.h"

namespace rewardc::cli {
namespace {

// Whether the native tier's compiler can be run: an absolute path that is an
// executable file, or a bare name found on PATH.
bool CompilerFound(const std::string& compiler) {
  namespace fs = std::filesystem;
  std::error_code ec;
  auto executable = [&](const fs::path& p) {
    return fs::is_regular_file(p, ec) &&
           (fs::status(p, ec).permissions() & fs::perms::others_exec) != fs::perms::none;
  };
  if (compiler.find('/') != std::string::npos) return executable(compiler);
  const char* path = std::getenv("PATH");
  std::string dirs = path == nullptr ? "" : path;
  size_t start = 0;
  while (start <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    if (end > start && executable(fs::path(dirs.substr(start, end - start)) / compiler)) {
      return true;
    }
    start = end + 1;
  }
  return false;
}

}  // namespace

std::string VersionNumber() { return REWARDC_VERSION; }

std::string VersionText() {
  std::string text = fmt::format("rewardc {}\n", REWARDC_VERSION);
  text += fmt::format("build: {} with {}{}\n", REWARDC_BUILD_TYPE, REWARDC_COMPILER,
                      REWARDC_SANITIZED ? ", ASan + UBSan" : "");
  const std::string compiler = runtime::NativeCompiler({});
  text += fmt::format("native tier: {} (compiler {}{}; cache {})\n",
                      CompilerFound(compiler) ? "available" : "off, no compiler found", compiler,
                      std::getenv("REWARDC_CXX") != nullptr ? ", from $REWARDC_CXX" : "",
                      runtime::NativeCacheDir({}).string());
  text += "MPI: " + dist::Description() + "\n";
  text += fmt::format("Python module: {}\n", REWARDC_PYTHON_MODULE_STATUS);
  text += "libraries: " + compiler::AntlrRuntimeVersion() + ", " + sim::OdeVersion() + ", " +
          tuner::NloptVersion() + ", " + llm::CurlVersion() + "\n";
  text += fmt::format(
      "headers: Eigen {}.{}.{}, fmt {}.{}.{}, nlohmann_json {}.{}.{}, toml++ {}.{}.{}, CLI11 {}",
      EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, FMT_VERSION / 10000,
      FMT_VERSION / 100 % 100, FMT_VERSION % 100, NLOHMANN_JSON_VERSION_MAJOR,
      NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH, TOML_LIB_MAJOR, TOML_LIB_MINOR,
      TOML_LIB_PATCH, CLI11_VERSION);
  return text;
}

}  // namespace rewardc::cli
