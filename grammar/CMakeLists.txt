# grammar: the reward language's ANTLR grammar, the parser generated from it
# at build time (never committed), and the layout token source.
# Depends on no other project folder.
find_program(ANTLR4_TOOL antlr4 REQUIRED)

set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(GEN_SOURCES
  ${GEN_DIR}/RewardLexer.cpp ${GEN_DIR}/RewardParser.cpp
  ${GEN_DIR}/RewardParserVisitor.cpp ${GEN_DIR}/RewardParserBaseVisitor.cpp)
set(GEN_HEADERS
  ${GEN_DIR}/RewardLexer.h ${GEN_DIR}/RewardParser.h
  ${GEN_DIR}/RewardParserVisitor.h ${GEN_DIR}/RewardParserBaseVisitor.h)

add_custom_command(
  OUTPUT ${GEN_SOURCES} ${GEN_HEADERS}
  COMMAND ${ANTLR4_TOOL} -Dlanguage=Cpp -no-listener -visitor -Xexact-output-dir
          -package rewardc::grammar::gen -o ${GEN_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/RewardLexer.g4 ${CMAKE_CURRENT_SOURCE_DIR}/RewardParser.g4
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/RewardLexer.g4 ${CMAKE_CURRENT_SOURCE_DIR}/RewardParser.g4
  COMMENT "Generating the reward parser with ANTLR"
  VERBATIM)

# Generated code: built with warnings off, included as a system header.
add_library(rewardc_grammar_gen STATIC ${GEN_SOURCES})
# ANTLR 4.7.2 writes u8"..." literals into std::string: C++17 semantics for char8_t.
target_compile_options(rewardc_grammar_gen PRIVATE -w -fno-char8_t)
target_include_directories(rewardc_grammar_gen SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(rewardc_grammar_gen PUBLIC antlr4_shared)
# ANTLR4_INCLUDE_DIR comes from the runtime's CMake package (find_package(antlr4-runtime)).
target_include_directories(rewardc_grammar_gen SYSTEM PUBLIC ${ANTLR4_INCLUDE_DIR})
set_target_properties(rewardc_grammar_gen PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(rewardc_grammar token_source.cc)
rewardc_target_defaults(rewardc_grammar)
target_link_libraries(rewardc_grammar PUBLIC rewardc_grammar_gen)
