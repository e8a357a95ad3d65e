# dist_tests: the work-item map in one process (no MPI needed).
rewardc_add_test(dist_tests SOURCES dist_test.cc LIBS rewardc_dist)

# mpi_tests: the built `rewardc` under mpirun (FindMPI's MPIEXEC_EXECUTABLE,
# --oversubscribe: more ranks than cores), against the same commands in one
# process. Label `mpi`; only in a build with MPI.
if(REWARDC_HAVE_MPI)
  add_executable(mpi_tests mpi_test.cc)
  rewardc_target_defaults(mpi_tests)
  target_link_libraries(mpi_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_compile_definitions(mpi_tests PRIVATE
    REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}"
    REWARDC_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(mpi_tests rewardc)
  gtest_discover_tests(mpi_tests DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${REWARDC_TEST_TIMEOUT} LABELS mpi)
endif()
