# tuner_tests: parameter selection and bounds, the search on synthetic
# objectives (every algorithm, budgets, failures) and Tune with a fake
# objective; fast, no training.
rewardc_add_test(tuner_tests
  SOURCES params_test.cc nlopt_search_test.cc tune_test.cc
  LIBS rewardc_tuner rewardc_compiler rewardc_tasks)
