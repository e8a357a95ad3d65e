# tasks_tests: the task-file loader and the nine shipped task files.
rewardc_add_test(tasks_tests SOURCES task_spec_test.cc LIBS rewardc_tasks)
