file(GLOB_RECURSE SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
rewardc_add_test(sim_tests SOURCES ${SIM_TEST_SOURCES} LIBS rewardc_sim)
# the arm's learning smoke test needs the compiler and the trainer as well
rewardc_add_test(arm_training_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/arm/arm_training_smoke.cc
                 LIBS rewardc_rl rewardc_compiler rewardc_sim)
