# tuner: derivative-free tuning of a reward's constants. May include runtime and
# tasks only; never design/ or cli/ (design/ includes us and supplies the objective).
# NLopt comes from Debian's libnlopt-cxx-dev; only nlopt_search.cc includes it.
find_library(NLOPT_CXX nlopt_cxx REQUIRED)
find_path(NLOPT_INCLUDE_DIR nlopt.hpp REQUIRED)

add_library(rewardc_tuner nlopt_search.cc params.cc tune.cc)
rewardc_target_defaults(rewardc_tuner)
target_include_directories(rewardc_tuner SYSTEM PRIVATE ${NLOPT_INCLUDE_DIR})
target_link_libraries(rewardc_tuner PUBLIC rewardc_base rewardc_runtime rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json
                                    PRIVATE ${NLOPT_CXX})
