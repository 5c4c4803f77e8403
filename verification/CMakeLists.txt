find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per suite; the ctest label says what kind of check it is (DESIGN.md lesson 7).
function(fineflow_suite name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fineflow_core GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
file(GLOB physics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
if(unit_sources)
  fineflow_suite(unit_tests unit ${unit_sources})
endif()
if(physics_sources)
  fineflow_suite(physics_tests physics ${physics_sources})
endif()
