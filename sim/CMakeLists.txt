# sim: batched environments. What the robots share (the VecEnv interface, the
# batch plumbing every ODE robot derives from (batch_env.h), ODE set-up, [env]
# reading, the task-env factory) sits here; each robot lives in a folder of
# its own.
# May include runtime/ and tasks/. Every .cc below this folder is part of the library.
file(GLOB_RECURSE REWARDC_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(rewardc_sim ${REWARDC_SIM_SOURCES})
rewardc_target_defaults(rewardc_sim)
target_link_libraries(rewardc_sim PUBLIC rewardc_base rewardc_runtime rewardc_tasks PkgConfig::ODE Threads::Threads fmt::fmt)
# `rewardc --version` names the ODE it was built against.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/ode.cc PROPERTIES COMPILE_DEFINITIONS REWARDC_ODE_VERSION="${ODE_VERSION}")
