# The engine: math, filter, planners and mission loop. No I/O, no JSON.
file(GLOB ECASO_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ecaso_engine STATIC ${ECASO_ENGINE_SOURCES})
target_include_directories(ecaso_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ecaso_engine PUBLIC Eigen3::Eigen Boost::headers
                                   PRIVATE PkgConfig::BONMIN PkgConfig::IPOPT Threads::Threads)
target_compile_definitions(ecaso_engine PUBLIC ECASO_STEP_GUARD_SCALE=${ECASO_STEP_GUARD_SCALE_VALUE})
