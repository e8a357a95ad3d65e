# benchmarks: programs that print a table and write JSON (never timed tests).

# rewardc_bench_json: bench_json.h, the one way a benchmark writes its JSON.
add_library(rewardc_bench_json INTERFACE)
target_link_libraries(rewardc_bench_json INTERFACE rewardc_base fmt::fmt nlohmann_json::nlohmann_json)

# check_bench: front-end speed on the paper corpus (or the shipped manual rewards).
add_executable(check_bench check_bench.cc)
rewardc_target_defaults(check_bench)
target_compile_definitions(check_bench PRIVATE REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(check_bench PRIVATE rewardc_bench_json rewardc_compiler rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)

# sim_bench: quadcopter and manipulator env steps per second per core.
add_executable(sim_bench sim_bench.cc)
rewardc_target_defaults(sim_bench)
target_link_libraries(sim_bench PRIVATE rewardc_bench_json rewardc_sim rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)

# ppo_bench: PPO samples per second and where the time goes (pendulum).
add_executable(ppo_bench ppo_bench.cc)
rewardc_target_defaults(ppo_bench)
target_link_libraries(ppo_bench PRIVATE rewardc_bench_json rewardc_rl rewardc_compiler rewardc_sim fmt::fmt nlohmann_json::nlohmann_json)

# pendulum_reproduce: the pendulum learning check run by scripts/reproduce-pendulum.
add_executable(pendulum_reproduce pendulum_reproduce.cc)
rewardc_target_defaults(pendulum_reproduce)
target_link_libraries(pendulum_reproduce PRIVATE rewardc_bench_json rewardc_rl fmt::fmt nlohmann_json::nlohmann_json)

# rewardc_handwritten_rewards: the nine manual rewards written by hand in C++
# (the training reward of quadcopter_train, the baseline for compiled rewards).
add_library(rewardc_handwritten_rewards STATIC handwritten_rewards.cc)
rewardc_target_defaults(rewardc_handwritten_rewards)
target_link_libraries(rewardc_handwritten_rewards PUBLIC rewardc_runtime fmt::fmt)

# quadcopter_train: PPO on a quadcopter task's manual reward, then 100 trials' success rate.
add_executable(quadcopter_train quadcopter_train.cc)
rewardc_target_defaults(quadcopter_train)
target_link_libraries(quadcopter_train PRIVATE rewardc_bench_json rewardc_handwritten_rewards rewardc_rl rewardc_sim rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)

# stl_bench: STL monitor cost per sample.
add_executable(stl_bench stl_bench.cc)
rewardc_target_defaults(stl_bench)
target_link_libraries(stl_bench PRIVATE rewardc_bench_json rewardc_runtime fmt::fmt nlohmann_json::nlohmann_json)

# lower_bench: compiled manual rewards vs hand-written C++, CPython and numpy; compile time.
add_executable(lower_bench lower_bench.cc)
rewardc_target_defaults(lower_bench)
target_compile_definitions(lower_bench PRIVATE REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" REWARDC_NUMPY_PYTHON="${REWARDC_NUMPY_PYTHON}")
target_link_libraries(lower_bench PRIVATE rewardc_bench_json rewardc_handwritten_rewards rewardc_compiler rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)

# module_bench_ref: the C++ side of module_bench.py (the Python module's
# overhead over the same calls made from C++).
add_executable(module_bench_ref module_bench_ref.cc)
rewardc_target_defaults(module_bench_ref)
target_link_libraries(module_bench_ref PRIVATE rewardc_bench_json rewardc_compiler rewardc_sim rewardc_tasks nlohmann_json::nlohmann_json)

# report_bench: size and render time of a 5-iteration, 4-candidate design session's report.
add_executable(report_bench report_bench.cc)
rewardc_target_defaults(report_bench)
target_compile_definitions(report_bench PRIVATE REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(report_bench PRIVATE rewardc_bench_json rewardc_design rewardc_report rewardc_sim rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)

# quadruped_physics: accuracy and cost of the ODE quadruped per physics step, solver and drive law.
add_executable(quadruped_physics quadruped_physics.cc)
rewardc_target_defaults(quadruped_physics)
target_link_libraries(quadruped_physics PRIVATE rewardc_bench_json rewardc_sim fmt::fmt nlohmann_json::nlohmann_json)

# quadruped_gait: foot penetration, landing speed and base contacts of a trained quadruped policy.
add_executable(quadruped_gait quadruped_gait.cc)
rewardc_target_defaults(quadruped_gait)
target_link_libraries(quadruped_gait PRIVATE rewardc_bench_json rewardc_rl rewardc_sim rewardc_tasks fmt::fmt nlohmann_json::nlohmann_json)
