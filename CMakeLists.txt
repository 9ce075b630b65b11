cmake_minimum_required(VERSION 3.25)
project(quadsim VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the Monte-Carlo study is the product and it must be fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(QUADSIM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(QUADSIM_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(QUADSIM_FUZZ "Build the libFuzzer target (needs clang)" OFF)
set(QUADSIM_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined or thread")

# Link-time optimisation for optimised builds: the per-sample loop crosses translation units (plant,
# controller, reference, monitor); LTO inlines across them (measured: RK4 flights -8 %, CVODE -3 %).
option(QUADSIM_LTO "Link-time optimisation in Release builds" ON)
if(QUADSIM_LTO AND NOT QUADSIM_SANITIZE AND NOT QUADSIM_FUZZ AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  include(CheckIPOSupported)
  check_ipo_supported(RESULT quadsim_ipo_ok OUTPUT quadsim_ipo_msg LANGUAGES CXX)
  if(quadsim_ipo_ok)
    set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
  else()
    message(STATUS "quadsim: LTO not supported here, building without it (${quadsim_ipo_msg})")
  endif()
endif()

if(QUADSIM_SANITIZE)
  add_compile_options(-fsanitize=${QUADSIM_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${QUADSIM_SANITIZE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# Boost.Math (header-only, Debian libboost-math-dev): the beta quantile (ibeta_inv) behind the exact
# Clopper-Pearson intervals of the Monte-Carlo report (src/verify/statistics.cpp).
find_package(Boost REQUIRED)
# NLopt (Debian libnlopt-cxx-dev): the box-constrained optimisers of `quadsim falsify`
# (src/montecarlo/falsify.cpp).
find_package(NLopt REQUIRED)

# The simulator core: every module under src/ except the CLI.
file(GLOB_RECURSE QUADSIM_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
list(FILTER QUADSIM_CORE_SOURCES EXCLUDE REGEX "/src/(cli|python)/")
add_library(quadsim_core STATIC ${QUADSIM_CORE_SOURCES})
target_include_directories(quadsim_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_options(quadsim_core PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(quadsim_core PUBLIC QUADSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(quadsim_core PUBLIC
  Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads Boost::headers NLopt::nlopt
  SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
  SUNDIALS::sunnonlinsolfixedpoint_shared SUNDIALS::sunnonlinsolnewton_shared)

# The command line: its subcommands as a library (quadsim_cli, also run in-process by the Python module's
# quadsim.command), and main.cpp.
file(GLOB QUADSIM_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
list(FILTER QUADSIM_CLI_SOURCES EXCLUDE REGEX "/src/cli/main\\.cpp$")
add_library(quadsim_cli STATIC ${QUADSIM_CLI_SOURCES})
target_link_libraries(quadsim_cli PUBLIC quadsim_core CLI11::CLI11)
target_include_directories(quadsim_cli PUBLIC ${PROJECT_SOURCE_DIR}/src)  # cli/command_line.hpp
add_executable(quadsim ${PROJECT_SOURCE_DIR}/src/cli/main.cpp)
target_link_libraries(quadsim PRIVATE quadsim_cli)

# Provenance of every summary and report (issue 15): the git commit, refreshed at every build, and the
# build's configuration, fixed at configure time.
add_custom_target(quadsim_git_provenance
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PROJECT_BINARY_DIR}/generated/quadsim_git.h
          -P ${PROJECT_SOURCE_DIR}/tools/cmake/provenance.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/quadsim_git.h
  COMMENT "quadsim: git provenance")
add_dependencies(quadsim_cli quadsim_git_provenance)
target_include_directories(quadsim_cli PRIVATE ${PROJECT_BINARY_DIR}/generated)
if(SUNDIALS_DIR MATCHES "_deps/sundials-install")
  set(quadsim_sundials_build "optimised source build (tools/build_sundials.sh)")
else()
  set(quadsim_sundials_build "system package")
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" quadsim_bt)
target_compile_definitions(quadsim_cli PRIVATE
  QUADSIM_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  QUADSIM_CXX_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${quadsim_bt}}"
  QUADSIM_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  QUADSIM_SUNDIALS_BUILD="${quadsim_sundials_build}")
target_compile_options(quadsim_cli PRIVATE -Wall -Wextra)
target_compile_options(quadsim PRIVATE -Wall -Wextra)
target_compile_definitions(quadsim_cli PRIVATE QUADSIM_SOURCE_CONFIGS="${PROJECT_SOURCE_DIR}/configs")

# quadsim from Python (docs/python.md): the _quadsim extension (pybind11-dev, python3-dev) and the quadsim
# package, importable from the build tree (PYTHONPATH=build/python). The core is then position-independent;
# -fno-semantic-interposition keeps its calls as direct (and inlinable) as in an executable.
option(QUADSIM_BUILD_PYTHON "Build the quadsim Python module when pybind11 is installed" ON)
if(QUADSIM_BUILD_PYTHON)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for (Debian's)")
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    set_target_properties(quadsim_core quadsim_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(quadsim_core PRIVATE -fno-semantic-interposition)
    pybind11_add_module(_quadsim ${PROJECT_SOURCE_DIR}/src/python/module.cpp)
    target_link_libraries(_quadsim PRIVATE quadsim_cli)
    set_target_properties(_quadsim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/quadsim)
    file(GLOB quadsim_python_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/quadsim/*.py)
    foreach(f IN LISTS quadsim_python_sources)
      get_filename_component(name ${f} NAME)
      configure_file(${f} ${PROJECT_BINARY_DIR}/python/quadsim/${name} COPYONLY)
    endforeach()
    configure_file(${PROJECT_SOURCE_DIR}/src/python/quadsim/_paths.py.in ${PROJECT_BINARY_DIR}/python/quadsim/_paths.py @ONLY)
  else()
    message(STATUS "quadsim: pybind11 not found (apt-get install pybind11-dev): the Python module is not built")
  endif()
endif()


if(QUADSIM_BUILD_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

if(QUADSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(QUADSIM_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
  add_subdirectory(tests/fuzz)
endif()
