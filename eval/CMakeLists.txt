# eval: trials of a policy judged by STL goals and objective metrics, and the
# feedback text. May include sim/, rl/, runtime/, tasks/ (compiled goals and
# metrics come in through runtime interfaces, not from compiler/).
add_library(rewardc_eval evaluate.cc report.cc)
rewardc_target_defaults(rewardc_eval)
target_link_libraries(rewardc_eval PUBLIC rewardc_rl rewardc_sim rewardc_runtime rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)
