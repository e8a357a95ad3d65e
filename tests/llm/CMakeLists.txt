# rewardc_fake_http: the scripted loopback HTTP server (fake_server.h), for
# any test that needs an LLM endpoint (llm_tests, the design-loop tests).
add_library(rewardc_fake_http STATIC fake_server.cc)
rewardc_target_defaults(rewardc_fake_http)
target_link_libraries(rewardc_fake_http PUBLIC Threads::Threads PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

# llm_tests: the OpenAI and Anthropic clients, the transport and the options.
rewardc_add_test(llm_tests
  SOURCES http_test.cc options_test.cc openai_test.cc anthropic_test.cc
  LIBS rewardc_llm rewardc_fake_http nlohmann_json::nlohmann_json)
