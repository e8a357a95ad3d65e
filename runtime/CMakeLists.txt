# runtime: observation layout, batched reward programs (interpreted, or
# native through the system's C++ compiler), STL monitors.
# Depends on no other project folder.
add_library(rewardc_runtime obs_layout.cc program.cc native.cc stl.cc)
rewardc_target_defaults(rewardc_runtime)
# OpenSSL: SHA-256 of the native tier's cache keys and cached libraries.
find_package(OpenSSL REQUIRED)
target_link_libraries(rewardc_runtime PUBLIC fmt::fmt PRIVATE ${CMAKE_DL_LIBS} OpenSSL::Crypto)

# The native tier pastes scalar_ops.h into every kernel it generates: the
# header becomes a string literal here, rewritten when the header changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scalar_ops.h)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scalar_ops.h scalar_ops_text)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/native_prelude.inc
     CONTENT "R\"rewardc_prelude(@scalar_ops_text@)rewardc_prelude\"\n" @ONLY)
target_include_directories(rewardc_runtime PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
# The compiler kernels are built with unless REWARDC_CXX says otherwise.
target_compile_definitions(rewardc_runtime PRIVATE REWARDC_NATIVE_DEFAULT_CXX="${CMAKE_CXX_COMPILER}")
# ... and the instruction set rewardc itself is built for (REWARDC_ARCH, the
# top CMakeLists.txt; empty for the baseline): a kernel then runs wherever
# rewardc does, and its loops are as wide as the interpreter's (AVX2: four
# doubles, not SSE2's two).
target_compile_definitions(rewardc_runtime PRIVATE REWARDC_NATIVE_ARCH_FLAG="${REWARDC_ARCH_FLAG}")
# The interpreter's loops: without errno from libm, std::sqrt vectorises (the
# same correctly rounded results; the native tier's kernels are built so too).
set_source_files_properties(program.cc PROPERTIES COMPILE_OPTIONS -fno-math-errno)
