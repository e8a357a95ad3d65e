cmake_minimum_required(VERSION 3.25)
project(rewardc VERSION 0.1.0 LANGUAGES CXX)

# --- toolchain -------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(REWARDC_WERROR "treat warnings in project code as errors" ON)
option(REWARDC_BUILD_TESTS "build the test suite" ON)
option(REWARDC_BUILD_BENCH "build the benchmarks" ON)
option(REWARDC_SANITIZE "build with AddressSanitizer and UBSan" OFF)
# The test binaries, cli/, design/ and report/ (no hot loop, many heavy
# headers) compile 8 sources per translation unit (README, "Quick start");
# OFF gives one translation unit per source, e.g. for tools that read
# compile_commands.json file by file.
option(REWARDC_UNITY_BUILD "unity builds for the tests and the command line" ON)

# Warnings apply to project targets only (generated ANTLR code opts out).
set(REWARDC_WARNINGS -Wall -Wextra)
if(REWARDC_WERROR)
  list(APPEND REWARDC_WARNINGS -Werror)
endif()
# GCC 12 reports -Wrestrict inside std::string's operator+ at -O2/-O3 (GCC bug
# 105329, fixed in GCC 13): a false positive in the standard library.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND REWARDC_WARNINGS -Wno-restrict)
endif()
# With -fsanitize=address, GCC 12 to 14 warn that std::regex's std::function
# members may be used uninitialized, inside libstdc++ (GCC bug 105616): the
# warning stays on in the normal build.
if(REWARDC_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND REWARDC_WARNINGS -Wno-maybe-uninitialized)
endif()
# UBSan's checks do not recover: the first report ends the process, so it
# fails a test whatever UBSAN_OPTIONS says (scripts/sanitize-tests).
if(REWARDC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Position-independent code everywhere: the Python module (python/) links
# the project's static libraries into a shared object. Executables were
# position-independent already (Debian's gcc builds PIE by default);
# -fno-semantic-interposition keeps calls inside a library as direct (and
# inlinable) as they are in PIE code, since nothing interposes our symbols.
# Measured: no difference in reward evaluation or simulation CPU time
# (README, "The Python module's cost").
# -DCMAKE_POSITION_INDEPENDENT_CODE=OFF turns both off (and skips the module).
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
if(CMAKE_POSITION_INDEPENDENT_CODE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-fno-semantic-interposition)
endif()

# Instruction set. The policy and value networks are float32 matrix products
# (Eigen, header-only, rl/); with AVX2 and FMA they run about twice as fast as
# with the x86-64 baseline (SSE2) that compilers target by default
# (bench/ppo_bench, README "Training speed"). `auto` builds for x86-64-v3
# (AVX2, FMA, BMI2: every x86-64 CPU since about 2015) when the building
# machine has it, `none` keeps the compiler's default, anything else is passed
# as -march=. Not -march=native: on CPUs with AVX-512 that would give binaries
# valgrind (callgrind, our load-independent profiler) cannot run. The flag is
# global, because Eigen's objects must have one alignment in every file that
# creates or frees them. -ffp-contract=off goes with it: GCC would otherwise
# fuse a * b + c into one FMA wherever it can in C++, changing results of the
# simulators and the reward interpreter, which the native tier matches bit for
# bit; Eigen's kernels call FMA explicitly and keep it.
set(REWARDC_ARCH "auto" CACHE STRING "instruction set: auto, none, or a -march= value")
set(REWARDC_ARCH_FLAG "")
if(REWARDC_ARCH STREQUAL "auto")
  if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    include(CheckCXXSourceRuns)
    set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
    check_cxx_source_runs([=[
      int main() {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
               __builtin_cpu_supports("bmi2") ? 0 : 1;
      }]=] REWARDC_HOST_HAS_X86_64_V3)
    unset(CMAKE_REQUIRED_FLAGS)
    if(REWARDC_HOST_HAS_X86_64_V3)
      set(REWARDC_ARCH_FLAG "-march=x86-64-v3")
    endif()
  endif()
elseif(NOT REWARDC_ARCH STREQUAL "none")
  set(REWARDC_ARCH_FLAG "-march=${REWARDC_ARCH}")
endif()
if(REWARDC_ARCH_FLAG)
  add_compile_options(${REWARDC_ARCH_FLAG} -ffp-contract=off)
endif()
message(STATUS "rewardc instruction set: ${REWARDC_ARCH_FLAG} (REWARDC_ARCH=${REWARDC_ARCH})")

# rewardc_target_defaults(target): warnings and the repo-root include path.
# The tests' and the command line's own code runs no hot loop (training,
# simulation and reward evaluation are in the libraries they link), so a
# Release build compiles tests/ and cli/ at -O1: these files are most of the
# build, and -O1 halves their compile time against -O3 (tests/cli/cli_test.cc:
# 6.7 s of CPU against 12.2). Results do not depend on the level:
# -ffp-contract=off and no fast-math. bench/ keeps -O3 (its hand-written
# reference rewards are timed).
set(REWARDC_LIGHT_OPT "")
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  set(REWARDC_LIGHT_OPT -O1)
endif()

function(rewardc_target_defaults target)
  target_compile_options(${target} PRIVATE ${REWARDC_WARNINGS})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

# --- dependencies (Debian packages; see scripts/install-deps) --------------
find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(antlr4-runtime REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
# MPI (Open MPI: openmpi-bin, libopenmpi-dev) is optional: with it, dist/
# spreads work items over the ranks of `mpirun -n P`; without it, or with
# -DREWARDC_MPI=OFF, everything runs in one process.
option(REWARDC_MPI "spread work items over MPI ranks when MPI is found" ON)
set(REWARDC_HAVE_MPI OFF)
if(REWARDC_MPI)
  # MPI's C API from C++; not the deprecated C++ bindings
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(REWARDC_HAVE_MPI ON)
  endif()
endif()
message(STATUS "rewardc MPI: ${REWARDC_HAVE_MPI} (REWARDC_MPI=${REWARDC_MPI})")

# --- layers, lowest first (docs/ARCHITECTURE.md) ----------------------------
add_subdirectory(base)
add_subdirectory(dist)
add_subdirectory(runtime)
add_subdirectory(tasks)
add_subdirectory(llm)
add_subdirectory(grammar)
add_subdirectory(compiler)
add_subdirectory(sim)
add_subdirectory(rl)
add_subdirectory(eval)
add_subdirectory(tuner)
add_subdirectory(report)
add_subdirectory(design)
add_subdirectory(python)  # before cli/: `rewardc --version` says whether it was built
add_subdirectory(cli)

if(REWARDC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(REWARDC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

option(REWARDC_FUZZ "build the libFuzzer harnesses (clang only)" OFF)
if(REWARDC_FUZZ)
  add_subdirectory(fuzz)
endif()
