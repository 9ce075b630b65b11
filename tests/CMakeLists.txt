find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(quadsim_catch_main OBJECT catch_main.cpp)
target_link_libraries(quadsim_catch_main PUBLIC Catch2::Catch2)

# One executable per module folder tests/<module>/ (mirrors src/<module>/), one ctest per
# TEST_CASE, labelled with the module name. Folder "stability" carries the ctest label
# "stability" (the stability-proof regression of the default run).
file(GLOB QUADSIM_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${QUADSIM_TEST_DIRS})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(module ${dir} NAME)
  if(module STREQUAL "fuzz" OR module STREQUAL "data")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(test_${module} ${sources} $<TARGET_OBJECTS:quadsim_catch_main>)
  target_link_libraries(test_${module} PRIVATE quadsim_core Catch2::Catch2)
  target_compile_definitions(test_${module} PRIVATE
    QUADSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADSIM_BINARY="$<TARGET_FILE:quadsim>")
  add_dependencies(test_${module} quadsim)
  # -w NoTests: a ctest whose name matches no test case fails instead of passing empty (a ';' in a test
  # name splits it into two names that match nothing, and such tests had silently not run).
  catch_discover_tests(test_${module}
    TEST_PREFIX "${module}: "
    EXTRA_ARGS -w NoTests
    PROPERTIES LABELS ${module} TIMEOUT 900)
endforeach()

# The scale-out recipes of docs/scale_out.md, run as written (tests/cli/scale_out.sh): the GNU parallel line
# (Debian's `parallel`, installed by tools/setup.sh; missing, the test fails) and the Slurm job-array
# script tools/slurm_montecarlo.sh with a fake array environment. Each merges 4 shards of a 40-run study
# and requires the report a single run gives.
add_test(NAME "cli: GNU parallel shards merge to the single run"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/scale_out.sh parallel $<TARGET_FILE:quadsim> ${PROJECT_SOURCE_DIR})
add_test(NAME "cli: Slurm job-array script passes --shard K/M and its shards merge to the single run"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/scale_out.sh slurm $<TARGET_FILE:quadsim> ${PROJECT_SOURCE_DIR})
set_tests_properties("cli: GNU parallel shards merge to the single run"
  "cli: Slurm job-array script passes --shard K/M and its shards merge to the single run"
  PROPERTIES LABELS cli TIMEOUT 300)

# The same Slurm script under a real single-node Slurm (tests/cli/slurm_real.sh): its own munged, slurmctld
# and slurmd (ports 16817-16818, state in a temporary directory), the array merged, an afterany merge job,
# a lost task re-run alone and a killed task requeued, each merge compared with a single run. Opt-in: it
# skips (exit 77) unless QUADSIM_SLURM_TEST=1 is set when ctest runs, it runs as root and Debian's
# slurm-wlm and munge are installed (tools/setup.sh does not install them):
#   QUADSIM_SLURM_TEST=1 ctest -L slurm
add_test(NAME "cli: Slurm job-array script under a real single-node Slurm: shards, afterany merge and re-run tasks merge to the single run"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/slurm_real.sh $<TARGET_FILE:quadsim> ${PROJECT_SOURCE_DIR})
set_tests_properties("cli: Slurm job-array script under a real single-node Slurm: shards, afterany merge and re-run tasks merge to the single run"
  PROPERTIES LABELS "cli;slurm" SKIP_RETURN_CODE 77 TIMEOUT 180)

# Every command shown in the fenced code blocks of README.md and docs/*.md (tests/cli/readme_commands.py):
# extracted from the pages themselves, so commands added there are picked up; each block runs in its own
# temporary copy of the repository layout, in page order, with large Monte-Carlo counts reduced to 20. setup.sh and
# sbatch are checked rather than run, ctest/cmake skipped; every reduction and skip is printed.
add_test(NAME "cli: every command shown in the README and docs/ runs"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/readme_commands.py $<TARGET_FILE:quadsim> ${PROJECT_SOURCE_DIR})
set_tests_properties("cli: every command shown in the README and docs/ runs" PROPERTIES LABELS cli TIMEOUT 600)

# Module dependencies point one way (../shared/LAYOUT.md; util <- math <- model <- control <- sim <- verify <-
# montecarlo <- io <- cli): tools/check_module_deps.py reads every #include "quadsim/<module>/..." and fails
# on a cycle or an edge against the order.
add_test(NAME "tools: module dependencies point one way, no cycles"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_module_deps.py --strict)
set_tests_properties("tools: module dependencies point one way, no cycles" PROPERTIES LABELS tools TIMEOUT 60)

# The shipped schema configs/schema/quadsim.config.schema.json is assembled from its base and one fragment
# per controller (configs/schema/controllers/) by tools/build_schema.py; --check fails, saying "run
# tools/build_schema.py", when a part was edited and the assembled file not rebuilt. (That each
# registered controller has exactly one fragment is checked in tests/io/test_schema.cpp, against the
# registry itself.)
add_test(NAME "tools: the shipped schema is what tools/build_schema.py assembles from its parts"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/build_schema.py --check)
set_tests_properties("tools: the shipped schema is what tools/build_schema.py assembles from its parts"
  PROPERTIES LABELS tools TIMEOUT 60)

# docs/configuration.md is generated from the assembled schema and docs/configuration.intro.md by
# tools/gen_config_docs.py; --check fails, saying "run tools/gen_config_docs.py", when either changed and
# the page was not regenerated.
add_test(NAME "tools: docs/configuration.md is what tools/gen_config_docs.py generates from the schema"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/gen_config_docs.py --check)
set_tests_properties("tools: docs/configuration.md is what tools/gen_config_docs.py generates from the schema"
  PROPERTIES LABELS tools TIMEOUT 60)
# The defaults that page shows are the schema's: each must be what the parser fills in (quadsim config show
# of small configs reaching every controller, reference and integrator form).
add_test(NAME "tools: every default of the config schema is what quadsim config show fills in"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/gen_config_docs.py --check-defaults $<TARGET_FILE:quadsim>)
set_tests_properties("tools: every default of the config schema is what quadsim config show fills in"
  PROPERTIES LABELS tools TIMEOUT 60)

# The README stays a guide (at most 250 lines, no table cell over 300 characters) and every relative link
# of README.md and docs/*.md resolves to a file, and its #anchor to a heading (tools/check_docs.py); the
# self-test first shows that each rule flags a bad page.
add_test(NAME "tools: the docs checker flags a long README, a long cell and a broken link (self-test)"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_docs.py --self-test)
add_test(NAME "tools: README.md is a guide and every relative link of README.md and docs/ resolves"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_docs.py)
set_tests_properties("tools: the docs checker flags a long README, a long cell and a broken link (self-test)"
  "tools: README.md is a guide and every relative link of README.md and docs/ resolves"
  PROPERTIES LABELS tools TIMEOUT 60)

# The fuzz dictionary tools/fuzz.sh hands to libFuzzer: tests/fuzz/config.dict's hand-written tokens plus
# every key and choice of the assembled schema (tools/fuzz_dict.py). Run here so the tool and the
# hand-written file stay usable without a clang fuzz build; it fails when the hand-written file lists a
# key or choice (those come from the schema) or has a malformed line.
add_test(NAME "tools: the fuzz dictionary is generated from the schema, the hand-written part lists no key"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/fuzz_dict.py --output ${CMAKE_CURRENT_BINARY_DIR}/fuzz-config.dict)
set_tests_properties("tools: the fuzz dictionary is generated from the schema, the hand-written part lists no key"
  PROPERTIES LABELS tools TIMEOUT 60)

# Every public type in include/quadsim/ has a doc comment directly above it (issue 16). The checker's
# own self-test runs first: built-in snippets with and without comments, which it must tell apart.
add_test(NAME "tools: the doc-comment checker flags an undocumented type (self-test)"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_doc_comments.py --self-test)
add_test(NAME "tools: every public type in include/quadsim has a doc comment"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_doc_comments.py)
set_tests_properties("tools: the doc-comment checker flags an undocumented type (self-test)"
  "tools: every public type in include/quadsim has a doc comment" PROPERTIES LABELS tools TIMEOUT 60)

# The Python tools' output paths and their shared module tools/_common.py (tests/tools/test_output_paths.py):
# a FIFO, a symlink (and one to a missing target), a character device, '-' and /dev/stdout, a directory;
# a missing numpy or matplotlib exits 2 with an install hint; no tool keeps a loader or atomic write of its own.
add_test(NAME "tools: output paths of the Python tools (FIFO, symlink, device, -) and tools/_common.py"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_output_paths.py ${PROJECT_SOURCE_DIR}/tools $<TARGET_FILE:quadsim>)
set_tests_properties("tools: output paths of the Python tools (FIFO, symlink, device, -) and tools/_common.py"
  PROPERTIES LABELS tools TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# tools/setup.sh, without installing or building anything (tests/tools/test_setup_script.py): usage errors
# exit 2 before anything runs; each mode's package list (--print-packages) is the documented one and covers
# every find_package() and the tools' Python imports; run installs and builds only what the binary needs
# (the quadsim target), test and build everything; libsundials-dev only on the SUNDIALS fallback path; one
# timing line per step. apt-get, dpkg-query, cmake and ctest are stubs there.
add_test(NAME "tools: setup.sh installs and builds per mode only what it needs, usage errors exit 2"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_setup_script.py ${PROJECT_SOURCE_DIR})
set_tests_properties("tools: setup.sh installs and builds per mode only what it needs, usage errors exit 2"
  PROPERTIES LABELS tools TIMEOUT 300)

# The Python module (docs/python.md), by pytest (Debian's python3-pytest) from the build tree, against the
# command line built beside it.
if(TARGET _quadsim)
  set(quadsim_py_module_test "python: the quadsim module flies, studies and certifies as the command line does (pytest)")
  set(quadsim_py_cluster_test "python: a study on a Dask LocalCluster merges to the command line's report, a killed worker losing nothing (pytest)")
  add_test(NAME "${quadsim_py_module_test}"
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_quadsim.py)
  # The Dask driver needs Debian's python3-distributed (tools/setup.sh test installs it).
  add_test(NAME "${quadsim_py_cluster_test}"
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_cluster.py)
  set_tests_properties("${quadsim_py_module_test}" "${quadsim_py_cluster_test}"
    PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;QUADSIM_BINARY=$<TARGET_FILE:quadsim>"
               LABELS python TIMEOUT 600)
endif()
