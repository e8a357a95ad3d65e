rewardc_add_test(cli_tests SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_tests rewardc)
