# cli: the rewardc executable. May include every other folder.
# -O1 in a Release build: see REWARDC_LIGHT_OPT in the top CMakeLists.txt.
add_compile_options(${REWARDC_LIGHT_OPT})
add_library(rewardc_cli_lib io.cc check.cc compile.cc eval.cc info.cc train.cc design.cc tune.cc report.cc version.cc)
rewardc_target_defaults(rewardc_cli_lib)
# One translation unit per 8 sources (CMake's unity build): each subcommand
# file includes CLI11, which is header-only in Debian 12 (2.1.2) and costs
# about 3.5 s of CPU per file that includes it.
set_target_properties(rewardc_cli_lib PROPERTIES UNITY_BUILD ${REWARDC_UNITY_BUILD})
target_link_libraries(rewardc_cli_lib PUBLIC rewardc_design rewardc_dist rewardc_report rewardc_tuner rewardc_llm rewardc_compiler rewardc_eval rewardc_rl rewardc_sim rewardc_tasks CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# what `rewardc --version` says of this build
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS
  "REWARDC_VERSION=\"${PROJECT_VERSION}\";REWARDC_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";REWARDC_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\";REWARDC_SANITIZED=$<BOOL:${REWARDC_SANITIZE}>;REWARDC_PYTHON_MODULE_STATUS=\"${REWARDC_PYTHON_MODULE_STATUS}\"")
target_link_libraries(rewardc_cli_lib PRIVATE Eigen3::Eigen tomlplusplus::tomlplusplus)

add_executable(rewardc main.cc)
rewardc_target_defaults(rewardc)
target_link_libraries(rewardc PRIVATE rewardc_cli_lib)
# the executable sits at build/rewardc, as the README says
set_target_properties(rewardc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
