rewardc_add_test(rl_tests
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/actor_critic_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/adam_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/gae_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/normalizer_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/policy_file_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ppo_loss_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ppo_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/quadruped_train_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/train_report_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ppo_settings_test.cc
    # the hand-written manual rewards (bench/), for the learning smoke test
    ${PROJECT_SOURCE_DIR}/bench/handwritten_rewards.cc
  LIBS rewardc_rl)
