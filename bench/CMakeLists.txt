add_executable(fineflow-bench-bed bed_throughput.cpp)
target_link_libraries(fineflow-bench-bed PRIVATE fineflow_core CLI11::CLI11)
target_compile_definitions(fineflow-bench-bed PRIVATE FINEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
