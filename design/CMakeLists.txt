# design: the self-refinement loop (prompts, sessions, replay). May include
# dist, compiler, eval, llm, report, rl, sim, tuner, runtime, tasks; never cli/.
add_library(rewardc_design assess.cc loop.cc prompt.cc replay.cc session.cc tune_round.cc work.cc)
rewardc_target_defaults(rewardc_design)
# one translation unit per 8 sources: see cli/CMakeLists.txt
set_target_properties(rewardc_design PROPERTIES UNITY_BUILD ${REWARDC_UNITY_BUILD})
target_link_libraries(rewardc_design PUBLIC rewardc_dist rewardc_report rewardc_tuner rewardc_compiler rewardc_eval rewardc_rl rewardc_sim rewardc_tasks
                                             fmt::fmt nlohmann_json::nlohmann_json)
