# Google Benchmark suite: one binary, ecaso_bench, from every bench/*.cpp.
file(GLOB ECASO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(ecaso_bench ${ECASO_BENCH_SOURCES})
target_include_directories(ecaso_bench PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(ecaso_bench PRIVATE ecaso_edge benchmark::benchmark_main)
target_compile_definitions(ecaso_bench PRIVATE ECASO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Clp (coinor-libclp-dev, installed with Bonmin) only for the packaged-QP comparison.
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
target_link_libraries(ecaso_bench PRIVATE PkgConfig::CLP)
