# One GoogleTest executable per *_test.cpp, so each area builds and runs on its own.
include(GoogleTest)
file(GLOB ECASO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${ECASO_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/engine/src ${PROJECT_SOURCE_DIR}/render/src)
  target_link_libraries(${name} PRIVATE ecaso_edge GTest::gtest_main PkgConfig::LIBPNG)
  target_compile_definitions(${name} PRIVATE ECASO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             ECASO_BINARY="$<TARGET_FILE:ecaso>")
  add_dependencies(${name} ecaso)
  ecaso_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()
# The QP solver test checks the dual active-set solver against Ipopt directly.
target_link_libraries(qp_solver_test PRIVATE PkgConfig::IPOPT)
