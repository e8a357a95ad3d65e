# llm: clients for language-model endpoints (OpenAI-compatible, Anthropic)
# behind llm/chat.h. Depends on no other project folder.
find_package(CURL REQUIRED)
add_library(rewardc_llm http.cc options.cc openai.cc anthropic.cc)
rewardc_target_defaults(rewardc_llm)
target_link_libraries(rewardc_llm PUBLIC fmt::fmt PRIVATE CURL::libcurl nlohmann_json::nlohmann_json)
