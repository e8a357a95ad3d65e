# compiler: AST, parsing (the only ANTLR user here), checking, diagnostics,
# rendering, printing. May include grammar/, runtime/, tasks/.
add_library(rewardc_compiler
  ast.cc builtins.cc check.cc check_builtins.cc check_expr.cc check_functions.cc check_names.cc check_stmt.cc interval.cc slice.cc components.cc compile.cc emit.cc lower.cc value_graph.cc rewrite.cc spec.cc diagnostics.cc extract.cc fold.cc frontend.cc parse.cc
  printer.cc render.cc source.cc types.cc)
rewardc_target_defaults(rewardc_compiler)
target_link_libraries(rewardc_compiler
  PUBLIC rewardc_tasks rewardc_runtime fmt::fmt nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE rewardc_grammar)
