# tasks: task specifications (TOML files) and their loader. Depends on no
# other project folder.
add_library(rewardc_tasks task_spec.cc)
rewardc_target_defaults(rewardc_tasks)
target_compile_definitions(rewardc_tasks PRIVATE REWARDC_SOURCE_TASKS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(rewardc_tasks PUBLIC fmt::fmt PRIVATE tomlplusplus::tomlplusplus)
