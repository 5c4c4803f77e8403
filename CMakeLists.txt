cmake_minimum_required(VERSION 3.25)
project(fineflow VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FINEFLOW_BUILD_TESTS "Build the verification suites" ON)
option(FINEFLOW_BUILD_BENCH "Build the benchmarks" ON)
# FINEFLOW_FAIL_WRITE (core/io/file_write.hpp): the verification suites fail a chosen write to
# check what it leaves behind; a build without them ignores the variable.
option(FINEFLOW_FAULT_INJECTION "Honour FINEFLOW_FAIL_WRITE (test builds)" ${FINEFLOW_BUILD_TESTS})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
# Numbers must not depend on the CPU the force kernel's runtime dispatch picks (engine.cpp): no
# FMA contraction. Nothing reads errno from the math library, so sqrt can be one instruction.
add_compile_options(-ffp-contract=off -fno-math-errno)
# The lane types (core/model/lanes.hpp) are 32-byte vectors passed between always-inline
# functions only; GCC's note that their ABI differs without AVX does not apply.
add_compile_options(-Wno-psabi)

# Provenance baked into the binary: build type, compiler, and the code version (git describe
# with a dirty flag) re-read at every build by cmake/version.cmake.
set(FINEFLOW_GENERATED ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_target(fineflow_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUTPUT=${FINEFLOW_GENERATED}/fineflow_version.hpp -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${FINEFLOW_GENERATED}/fineflow_version.hpp
  COMMENT "Recording the code version")

# One static library per layer (docs/architecture.md, "Layers"), each linked to the layers it may
# use, so the build enforces the layering: a layer's include root is a folder of the build tree
# holding a link to its own folder alone, and it sees the headers of the layers it links and no
# others, so an include of a higher layer's header fails to compile.
set(FINEFLOW_LAYERS ${CMAKE_CURRENT_BINARY_DIR}/layers)
function(fineflow_layer target folder)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "SOURCES;USES")
  set(root ${FINEFLOW_LAYERS}/${target})
  get_filename_component(parent ${root}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT IS_SYMLINK ${root}/${folder})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  endif()
  add_library(${target} STATIC ${arg_SOURCES})
  target_include_directories(${target} PUBLIC ${root})
  target_link_libraries(${target} PUBLIC ${arg_USES})
endfunction()

fineflow_layer(fineflow_model core/model
  SOURCES core/model/contact_model.cpp core/model/calibration.cpp)
# every layer is built with the same flags and definitions, the lowest layer's
target_link_libraries(fineflow_model PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_compile_definitions(fineflow_model PUBLIC
  FINEFLOW_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  FINEFLOW_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  FINEFLOW_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
fineflow_layer(fineflow_world core/world SOURCES core/world/walls.cpp USES fineflow_model)
# the thread team sits beside the model: no physics, used by the search, the engine and provenance
fineflow_layer(fineflow_threads core/threads SOURCES core/threads/team.cpp USES fineflow_model)
fineflow_layer(fineflow_search core/search SOURCES core/search/neighbour_list.cpp USES fineflow_world fineflow_threads)
fineflow_layer(fineflow_engine core/engine SOURCES core/engine/engine.cpp USES fineflow_search)
fineflow_layer(fineflow_io core/io
  SOURCES core/io/units.cpp core/io/file_write.cpp core/io/json_reader.cpp core/io/json_shapes.cpp core/io/canonical.cpp
          core/io/snapshot.cpp core/io/vtk.cpp core/io/provenance.cpp core/io/run_folder.cpp
          core/io/checkpoint.cpp core/io/world_export.cpp
  USES fineflow_world fineflow_threads)
add_dependencies(fineflow_io fineflow_version)
target_include_directories(fineflow_io PRIVATE ${FINEFLOW_GENERATED})
fineflow_layer(fineflow_metrics core/metrics
  SOURCES core/metrics/particle_set.cpp core/metrics/volume.cpp core/metrics/coordination.cpp
          core/metrics/surface.cpp core/metrics/projection_index.cpp core/metrics/flowability.cpp
          core/metrics/lognormal.cpp core/metrics/pile.cpp core/metrics/blade_flow.cpp
          core/metrics/repose.cpp core/metrics/adhesion.cpp
  USES fineflow_search fineflow_io)
fineflow_layer(fineflow_cases core/cases
  SOURCES core/cases/common.cpp core/cases/case_file.cpp core/cases/scene.cpp core/cases/psd.cpp
          core/cases/packing.cpp core/cases/deposition.cpp core/cases/powder_case.cpp
          core/cases/spreading.cpp core/cases/repose.cpp core/cases/adhesion.cpp core/cases/cases.cpp
  USES fineflow_engine fineflow_io)
fineflow_layer(fineflow_measure core/measure SOURCES core/measure/run_metrics.cpp USES fineflow_cases fineflow_metrics)
# The force kernel's AVX-512 clone writes its lane structs 256 bits at a time; GCC's default is
# to copy such structs 512 bits at a time, and a 512-bit load of two fresh 256-bit stores stalls
# (no store forwarding). Copies and stores capped at 256 bits: the same instructions otherwise,
# so the same numbers (docs/architecture.md).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mmove-max=256 -mstore-max=256" FINEFLOW_HAS_MOVE_MAX)
if(FINEFLOW_HAS_MOVE_MAX)
  set_source_files_properties(core/engine/engine.cpp PROPERTIES COMPILE_OPTIONS "-mmove-max=256;-mstore-max=256")
endif()

# All of core, for what sits above it (the command, the benchmarks, the tests), which include
# from the repository root.
add_library(fineflow_core INTERFACE)
target_include_directories(fineflow_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fineflow_core INTERFACE fineflow_measure)
if(FINEFLOW_FAULT_INJECTION)
  set_source_files_properties(core/io/file_write.cpp PROPERTIES COMPILE_DEFINITIONS FINEFLOW_FAULT_INJECTION)
endif()

add_subdirectory(results_db)

# The command sits above both libraries (app/ -> results_db/ -> core/).
add_executable(fineflow app/main.cpp app/db_command.cpp)
target_link_libraries(fineflow PRIVATE fineflow_core fineflow_results_db CLI11::CLI11)

# `cmake --install BUILD --prefix PREFIX`: the command in PREFIX/bin and what it and the study
# need under PREFIX/share/fineflow (the binary finds its data there, cases/psd.cpp).
include(GNUInstallDirs)
install(TARGETS fineflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(FINEFLOW_SHARE ${CMAKE_INSTALL_DATADIR}/fineflow)
install(DIRECTORY data/ DESTINATION ${FINEFLOW_SHARE}/data PATTERN "*.py" EXCLUDE)
foreach(package yade_cases pipeline fineflow_formats)
  install(DIRECTORY ${package}/ DESTINATION ${FINEFLOW_SHARE}/${package} PATTERN "__pycache__" EXCLUDE)
endforeach()
# the study from any folder: PREFIX/bin/fineflow-study runs PREFIX/share/fineflow/pipeline
install(PROGRAMS scripts/fineflow-study DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FINEFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(verification)
endif()
if(FINEFLOW_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
