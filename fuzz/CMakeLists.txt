# fuzz: libFuzzer harnesses for the compiler front end, the STL compiler and
# the whole compile -> evaluate path (issue 8). Built only with
# -DREWARDC_FUZZ=ON and clang; scripts/fuzz configures and runs them.
#
# Sanitizers: configure with -DREWARDC_SANITIZE=ON (asan + ubsan on every
# project target) and -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link (coverage
# instrumentation on the libraries); the harness executables below add
# -fsanitize=fuzzer, which links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "REWARDC_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

# ANTLR 4.9's Debian headers do not compile with clang: dfa::Vocabulary has
# const std::vector members without initialisers, so clang deletes its
# defaulted default constructor, which misc/InterpreterDataReader.h calls (gcc
# accepts it). For this build only, a copy of the runtime headers whose
# Vocabulary.h gives those members `{}` initialisers goes ahead of
# the runtime's own. Same layout and ABI as the prebuilt (gcc) library.
# The patch must find the exact text it replaces: with another runtime version
# (or a Debian fix) configuring stops and says so, instead of building against
# headers nobody checked.
set(REWARDC_ANTLR_SYSTEM_HEADERS ${ANTLR4_INCLUDE_DIR})
set(REWARDC_ANTLR_CLANG_HEADERS ${CMAKE_CURRENT_BINARY_DIR}/antlr4-runtime-clang)
file(READ ${REWARDC_ANTLR_SYSTEM_HEADERS}/Vocabulary.h vocabulary_h)
foreach(member _literalNames _symbolicNames _displayNames)
  string(FIND "${vocabulary_h}" "std::vector<std::string> const ${member};" found)
  if(found EQUAL -1)
    message(FATAL_ERROR "fuzz: ${REWARDC_ANTLR_SYSTEM_HEADERS}/Vocabulary.h (ANTLR runtime ${ANTLR_VERSION}) "
                        "has no line `std::vector<std::string> const ${member};`, which the clang patch "
                        "in fuzz/CMakeLists.txt replaces; check whether clang still needs the patch and update it")
  endif()
  string(REPLACE "std::vector<std::string> const ${member};" "std::vector<std::string> const ${member}{};"
         vocabulary_h "${vocabulary_h}")
endforeach()
file(COPY ${REWARDC_ANTLR_SYSTEM_HEADERS}/ DESTINATION ${REWARDC_ANTLR_CLANG_HEADERS} PATTERN Vocabulary.h EXCLUDE)
# Rewritten only when it changes, so reconfiguring does not rebuild the parser.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/Vocabulary.h.new "${vocabulary_h}")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/Vocabulary.h.new ${REWARDC_ANTLR_CLANG_HEADERS}/Vocabulary.h ONLY_IF_DIFFERENT)
target_include_directories(rewardc_grammar_gen SYSTEM BEFORE PUBLIC ${REWARDC_ANTLR_CLANG_HEADERS})

# rewardc_add_fuzzer(name SOURCES ... LIBS ...)
function(rewardc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  rewardc_target_defaults(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
endfunction()

rewardc_add_fuzzer(check_fuzzer SOURCES check_fuzzer.cc LIBS rewardc_compiler rewardc_tasks)
rewardc_add_fuzzer(stl_fuzzer SOURCES stl_fuzzer.cc LIBS rewardc_compiler rewardc_tasks)
# Differential: both compare compiled programs with the reference evaluator of tests/compiler.
set(REWARDC_REFERENCE ${PROJECT_SOURCE_DIR}/tests/compiler/reference_eval.cc)
rewardc_add_fuzzer(compile_fuzzer SOURCES compile_fuzzer.cc ${REWARDC_REFERENCE} ${PROJECT_SOURCE_DIR}/tests/compiler/name_safety.cc
                   LIBS rewardc_compiler rewardc_tasks rewardc_runtime)
# Structure-aware: bytes -> seed of the typed random program generator.
rewardc_add_fuzzer(random_fuzzer SOURCES random_fuzzer.cc ${PROJECT_SOURCE_DIR}/tests/compiler/random_program.cc
                   ${REWARDC_REFERENCE} LIBS rewardc_compiler rewardc_tasks rewardc_runtime)
# Names: fuzzed strings in every name of a reward -> the native source and its build (issue 14).
rewardc_add_fuzzer(names_fuzzer SOURCES names_fuzzer.cc ${PROJECT_SOURCE_DIR}/tests/compiler/name_safety.cc
                   LIBS rewardc_compiler rewardc_tasks rewardc_runtime)
# Task files: bytes -> LoadTaskFromString -> CompileSpec -> the quadcopter simulator.
rewardc_add_fuzzer(task_fuzzer SOURCES task_fuzzer.cc LIBS rewardc_compiler rewardc_tasks rewardc_runtime rewardc_sim)
