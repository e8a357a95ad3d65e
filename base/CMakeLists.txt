# base: what every layer shares (the random generator, the thread pool, files, the result types). Includes
# no other project folder; every folder may include it.
add_library(rewardc_base files.cc thread_pool.cc)
rewardc_target_defaults(rewardc_base)
target_link_libraries(rewardc_base PUBLIC Threads::Threads)
