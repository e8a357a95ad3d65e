# llm: clients for language-model endpoints (OpenAI-compatible, Anthropic)
# behind llm/chat.h. Depends on no other project folder but base/.
find_package(CURL REQUIRED)
add_library(rewardc_llm http.cc options.cc answer.cc openai.cc anthropic.cc)
rewardc_target_defaults(rewardc_llm)
target_link_libraries(rewardc_llm PUBLIC rewardc_base fmt::fmt PRIVATE CURL::libcurl nlohmann_json::nlohmann_json)
