# grammar_tests: the layout token source over the generated lexer.
rewardc_add_test(grammar_tests SOURCES token_source_test.cc LIBS rewardc_grammar)
