# libFuzzer target for the config parser (issue 8). Built only with -DQUADSIM_FUZZ=ON and clang;
# tools/fuzz.sh configures a separate build directory (build-fuzz) and runs it for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "QUADSIM_FUZZ=ON needs clang (CXX=clang++); the fuzz target is not built")
  return()
endif()

# Coverage instrumentation and ASan/UBSan (UB is fatal so the fuzzer stops on it) for the library
# under test as well as the harness; this build directory is for fuzzing only.
set(QUADSIM_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
target_compile_options(quadsim_core PRIVATE -fsanitize=fuzzer-no-link ${QUADSIM_FUZZ_SANITIZERS})
target_link_options(quadsim_core INTERFACE -fsanitize=address,undefined)

add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE quadsim_core)
target_compile_options(fuzz_config PRIVATE -fsanitize=fuzzer ${QUADSIM_FUZZ_SANITIZERS})
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer,address,undefined)
