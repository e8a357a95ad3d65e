# rl: PPO training and policy files. May include sim/, runtime/, tasks/.
# Every .cc in this folder is part of the library.
file(GLOB REWARDC_RL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(REWARDC_RL_SOURCES)
  add_library(rewardc_rl ${REWARDC_RL_SOURCES})
  rewardc_target_defaults(rewardc_rl)
  target_link_libraries(rewardc_rl PUBLIC rewardc_base rewardc_sim rewardc_runtime Eigen3::Eigen Threads::Threads fmt::fmt nlohmann_json::nlohmann_json)
endif()
