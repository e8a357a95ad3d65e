# sim: batched environments (ODE robots, small classic-control envs).
# May include runtime/ and tasks/. Every .cc in this folder is part of the library.
file(GLOB REWARDC_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(REWARDC_SIM_SOURCES)
  add_library(rewardc_sim ${REWARDC_SIM_SOURCES})
  rewardc_target_defaults(rewardc_sim)
  target_link_libraries(rewardc_sim PUBLIC rewardc_runtime rewardc_tasks PkgConfig::ODE Threads::Threads fmt::fmt)
endif()
