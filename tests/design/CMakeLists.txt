# design_tests: the self-refinement loop with scripted and replayed models,
# end-to-end runs through the OpenAI client and the loopback server, and
# SIGKILL/--resume runs of the built `rewardc` executable (e2e_test.cc).
rewardc_add_test(design_tests
  SOURCES assess_test.cc prompt_test.cc replay_test.cc session_test.cc loop_test.cc e2e_test.cc
          tune_round_test.cc work_test.cc
          fake_chat.cc
          ${PROJECT_SOURCE_DIR}/tests/llm/fake_server.cc
  LIBS rewardc_design rewardc_cli_lib rewardc_llm)
# e2e_test.cc runs ${PROJECT_BINARY_DIR}/rewardc
add_dependencies(design_tests rewardc)
