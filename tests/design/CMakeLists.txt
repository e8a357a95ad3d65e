# design_tests: the self-refinement loop with scripted and replayed models,
# and one end-to-end run through the OpenAI client and the loopback server.
rewardc_add_test(design_tests
  SOURCES files_test.cc prompt_test.cc replay_test.cc session_test.cc loop_test.cc fake_chat.cc
          ${PROJECT_SOURCE_DIR}/tests/llm/fake_server.cc
  LIBS rewardc_design rewardc_cli_lib rewardc_llm)
