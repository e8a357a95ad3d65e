# runtime: observation layout, batched reward programs, STL monitors.
# Depends on no other project folder.
add_library(rewardc_runtime obs_layout.cc program.cc stl.cc)
rewardc_target_defaults(rewardc_runtime)
target_link_libraries(rewardc_runtime PUBLIC fmt::fmt)
