# dist: work items handed out over MPI ranks (Open MPI), or run in-process
# without MPI. May include base/ only: what an item does is the caller's.
add_library(rewardc_dist dist.cc)
rewardc_target_defaults(rewardc_dist)
target_link_libraries(rewardc_dist PUBLIC rewardc_base nlohmann_json::nlohmann_json)
if(REWARDC_HAVE_MPI)
  target_link_libraries(rewardc_dist PRIVATE MPI::MPI_CXX)
  target_compile_definitions(rewardc_dist PRIVATE REWARDC_HAVE_MPI=1)
endif()
