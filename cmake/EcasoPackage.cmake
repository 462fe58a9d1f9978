# The library as a CMake package: `find_package(ecaso)` then link ecaso::engine (and ecaso::render).
# `cmake --install build --component ecaso_library --prefix <dir>` installs only this part: the two
# static libraries, their public headers, ecasoTargets.cmake and ecasoConfig(Version).cmake.
include(CMakePackageConfigHelpers)
set(ECASO_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ecaso)

# The engine alone when ECASO_BUILD_SERVER is off; the config file then asks for its dependencies only.
set(ECASO_PACKAGE_TARGETS ecaso_engine)
set(ECASO_PACKAGE_INCLUDES ${PROJECT_SOURCE_DIR}/engine/include/ ${PROJECT_BINARY_DIR}/engine/include/)
set(ECASO_PACKAGE_MODULES IPOPT:ipopt)
if(ECASO_WITH_BONMIN)
  list(APPEND ECASO_PACKAGE_MODULES BONMIN:bonmin)
endif()
if(ECASO_BUILD_SERVER)
  list(APPEND ECASO_PACKAGE_TARGETS ecaso_render)
  list(APPEND ECASO_PACKAGE_INCLUDES ${PROJECT_SOURCE_DIR}/render/include/)
  list(APPEND ECASO_PACKAGE_MODULES FREETYPE:freetype2 LIBPNG:libpng PLPLOT:plplot-c++ GLU:glu GIFLIB:libgif)
endif()
install(TARGETS ${ECASO_PACKAGE_TARGETS} EXPORT ecasoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT ecaso_library)
install(DIRECTORY ${ECASO_PACKAGE_INCLUDES}
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT ecaso_library FILES_MATCHING PATTERN "*.h")
install(EXPORT ecasoTargets NAMESPACE ecaso:: DESTINATION ${ECASO_CMAKE_INSTALL_DIR}
        COMPONENT ecaso_library)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ecasoConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/ecasoConfig.cmake
                              INSTALL_DESTINATION ${ECASO_CMAKE_INSTALL_DIR})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ecasoConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ecasoConfig.cmake ${PROJECT_BINARY_DIR}/ecasoConfigVersion.cmake
        DESTINATION ${ECASO_CMAKE_INSTALL_DIR} COMPONENT ecaso_library)
