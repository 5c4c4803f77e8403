find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per suite; the ctest label says what kind of check it is.
function(fineflow_suite name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fineflow_core GTest::gtest_main)
  # one thread unless a test asks for more (ctest runs suites side by side on 2 cores)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label}
                       ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE" DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
file(GLOB physics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
file(GLOB metrics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/metrics/*.cpp)
if(unit_sources)
  fineflow_suite(unit_tests unit ${unit_sources})
endif()
if(physics_sources)
  fineflow_suite(physics_tests physics ${physics_sources})
endif()

if(metrics_sources)
  fineflow_suite(metrics_tests metrics ${metrics_sources})
endif()

# suites that run the command line
foreach(suite unit_tests physics_tests metrics_tests)
  if(TARGET ${suite} AND TARGET fineflow)
    target_compile_definitions(${suite} PRIVATE FINEFLOW_BINARY="$<TARGET_FILE:fineflow>")
    add_dependencies(${suite} fineflow)
  endif()
endforeach()
# results_db: the library in process, and `fineflow db` as separate (parallel) processes.
file(GLOB db_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/db/*.cpp)
if(db_sources AND TARGET fineflow)
  fineflow_suite(db_tests db ${db_sources})
  target_link_libraries(db_tests PRIVATE fineflow_results_db)
  target_compile_definitions(db_tests PRIVATE FINEFLOW_BINARY="$<TARGET_FILE:fineflow>")
  add_dependencies(db_tests fineflow)
  add_test(NAME results_db_python
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/db/test_fineflow_results.py)
  set_tests_properties(results_db_python PROPERTIES LABELS db
    ENVIRONMENT "FINEFLOW_BINARY=$<TARGET_FILE:fineflow>;PYTHONPATH=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()

foreach(suite unit_tests physics_tests metrics_tests db_tests)
  if(TARGET ${suite})
    target_compile_definitions(${suite} PRIVATE FINEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    # the binary fails the writes FINEFLOW_FAIL_WRITE names (core/io/file_write.hpp)
    if(FINEFLOW_FAULT_INJECTION)
      target_compile_definitions(${suite} PRIVATE FINEFLOW_FAULT_INJECTION)
    endif()
  endif()
endforeach()

# End-to-end case runs at smoke scale (pytest driving the fineflow binary).
if(TARGET fineflow)
  foreach(suite spreading_e2e other_cases_e2e)
    add_test(NAME cases.${suite}
             COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/cases/test_${suite}.py)
    set_tests_properties(cases.${suite} PROPERTIES LABELS "physics;cases" TIMEOUT 900
                         ENVIRONMENT "FINEFLOW_BINARY=$<TARGET_FILE:fineflow>;FINEFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};OMP_WAIT_POLICY=PASSIVE")
  endforeach()
endif()

# Cross-code tests (label cross_code): the same case files through `fineflow run` and YADE
# (yade_cases/run_case.py), compared by pytest; they need YADE and numpy (scripts/install-deps).
find_program(FINEFLOW_YADE yade)
if(FINEFLOW_YADE AND TARGET fineflow)
  set(cross_code_dir ${CMAKE_CURRENT_SOURCE_DIR}/cross_code)
  foreach(entry
      "paper_impacts|test_paper_contacts.py::test_impact_agrees"
      "paper_sphere_on_wall|test_paper_contacts.py::test_sphere_on_wall_deceleration"
      "paper_escape|test_paper_adhesion.py::test_escape_critical_radius"
      "paper_cluster|test_paper_adhesion.py::test_cohesive_cluster_statistics"
      "paper_engine|test_yade_paper_engine.py"
      "viscel_bed|test_viscel_bed.py::test_settled_bed_statistics"
      "viscel_spreading_stages|test_viscel_powder_cases.py::test_spreading_runs_every_stage"
      "viscel_repose|test_viscel_powder_cases.py::test_repose_heap_statistics"
      "yade_resume|test_yade_resume.py")
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 name)
    list(GET parts 1 node)
    add_test(NAME cross_code.${name}
             COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider ${cross_code_dir}/${node}
             WORKING_DIRECTORY ${cross_code_dir})
    set_tests_properties(cross_code.${name} PROPERTIES LABELS cross_code TIMEOUT 900
      ENVIRONMENT "FINEFLOW_BINARY=$<TARGET_FILE:fineflow>;FINEFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
else()
  message(STATUS "yade not found: the cross_code tests are not registered (scripts/install-deps installs it)")
endif()

# pipeline (Python, label pipeline): one ctest per pytest file, so ctest -j2 runs them side by
# side; the tests call the fineflow binary just built.
if(TARGET fineflow)
  file(GLOB pipeline_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/test_*.py)
  foreach(test_file ${pipeline_tests})
    get_filename_component(test_name ${test_file} NAME_WE)
    string(REGEX REPLACE "^test_" "pipeline_" test_name ${test_name})
    add_test(NAME ${test_name}
             COMMAND /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${test_name} PROPERTIES LABELS pipeline TIMEOUT 1800
      # a test that pytest skipped (e.g. the end-to-end study before the case runners exist)
      # shows as skipped in ctest, not as passed
      SKIP_REGULAR_EXPRESSION "[0-9]+ skipped"
      ENVIRONMENT "FINEFLOW_BINARY=$<TARGET_FILE:fineflow>;PYTHONPATH=${PROJECT_SOURCE_DIR};OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()

# Slurm (label slurm): `pipeline study --executor slurm` against a real Slurm that the test starts
# on this host (munged, slurmctld, slurmd from slurm-wlm and munge: scripts/install-deps) and
# stops at the end; it must run as root, and says so when it cannot.
if(TARGET fineflow)
  add_test(NAME slurm.study
           COMMAND /usr/bin/python3 -m pytest -q -rs -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_study.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.study PROPERTIES LABELS slurm TIMEOUT 900
    SKIP_REGULAR_EXPRESSION "[0-9]+ skipped"
    ENVIRONMENT "FINEFLOW_BINARY=$<TARGET_FILE:fineflow>;PYTHONPATH=${PROJECT_SOURCE_DIR};OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
endif()

# `cmake --install` into a temporary prefix, and the installed binary, data, pipeline and YADE
# cases used from there.
if(TARGET fineflow)
  add_test(NAME install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
endif()

# The build enforces the layering (docs/architecture.md, "Layers"): a layer that includes a
# higher layer's header does not compile. Each check is an object library left out of the build,
# linked to its layer alone; its test builds it and passes when the compiler cannot find the
# higher layer's header (and fails if it compiles, or fails for another reason).
foreach(check world:engine metrics:cases)
  string(REPLACE ":" ";" pair ${check})
  list(GET pair 0 layer)
  list(GET pair 1 above)
  add_library(layer_check_${layer} OBJECT EXCLUDE_FROM_ALL layers/${layer}_includes_${above}.cpp)
  target_link_libraries(layer_check_${layer} PRIVATE fineflow_${layer})
  add_test(NAME layering.${layer}_cannot_include_${above}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layer_check_${layer})
  set_tests_properties(layering.${layer}_cannot_include_${above} PROPERTIES LABELS unit RESOURCE_LOCK build_tree
    PASS_REGULAR_EXPRESSION "core/${above}/[a-z_]+\\.hpp: No such file or directory")
endforeach()

# No two C++ modules include each other through any chain, within a layer too.
add_test(NAME layering.no_include_circle
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/layers/test_include_graph.py)
set_tests_properties(layering.no_include_circle PROPERTIES LABELS unit ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
