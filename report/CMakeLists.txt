# report: the HTML report of a folder rewardc wrote (design, train, tune,
# evaluation). Reads only those files; may include base/ and nothing else,
# so design/ and cli/ can both call it.
add_library(rewardc_report data.cc design.cc evaluation.cc html.cc page.cc plot.cc report.cc training.cc tuning.cc)
rewardc_target_defaults(rewardc_report)
# one translation unit per 8 sources: see cli/CMakeLists.txt
set_target_properties(rewardc_report PROPERTIES UNITY_BUILD ${REWARDC_UNITY_BUILD})
target_link_libraries(rewardc_report PUBLIC rewardc_base fmt::fmt nlohmann_json::nlohmann_json)
