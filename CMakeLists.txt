cmake_minimum_required(VERSION 3.25)
project(ecaso VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# ECASO_BUILD_SERVER=OFF builds the engine alone (Eigen, Boost, Ipopt and, with
# ECASO_WITH_BONMIN, Bonmin): no render library, no ecaso binary, and so no tests, benchmarks or
# fuzzers, which all run the binary. ECASO_WITH_BONMIN=OFF drops miqp_solver "bonmin", which
# Validate() then refuses by name.
option(ECASO_BUILD_SERVER "Build the render library, the ecaso binary and everything that runs it" ON)
option(ECASO_WITH_BONMIN "Build miqp's Bonmin solver (miqp_solver \"bonmin\")" ON)
option(ECASO_BUILD_TESTS "Build the GoogleTest suite (needs ECASO_BUILD_SERVER)" ON)
option(ECASO_BUILD_BENCH "Build the Google Benchmark suite (needs ECASO_BUILD_SERVER)" ON)
# The replay page's test in headless Chromium (node, npm ci's playwright-core, /usr/bin/chromium):
# on by default, and then it fails, not skips, where Chromium is missing.
option(ECASO_BROWSER_TESTS "Test the replay page in headless Chromium" ON)
if(NOT ECASO_BUILD_SERVER)
  set(ECASO_BUILD_TESTS OFF)
  set(ECASO_BUILD_BENCH OFF)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(ECASO_WITH_BONMIN)
  pkg_check_modules(BONMIN REQUIRED IMPORTED_TARGET bonmin)
endif()
if(ECASO_BUILD_SERVER)
  find_package(nlohmann_json 3.11 REQUIRED)
  find_package(CLI11 REQUIRED)
  # cpp-httplib is a compiled library here; its pkg-config -D flags must reach every user or it segfaults.
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
  pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
  # Debian's libgeographiclib-dev ships a pkg-config file and no CMake package config.
  pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
  # The live sessions' crash-safe store (libsqlite3-dev).
  pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
  find_library(OSMESA_LIBRARY OSMesa REQUIRED)
  # GLU's tessellator fills the mission picture's obstacles (polygons with holes) on the CPU.
  pkg_check_modules(GLU REQUIRED IMPORTED_TARGET glu)
  # The mission animation's GIF encoder (libgif-dev).
  pkg_check_modules(GIFLIB REQUIRED IMPORTED_TARGET libgif)
endif()

include(GNUInstallDirs)
# ecaso_warnings(<target>) and option ECASO_WERROR: engine, render, tests, bench and fuzz call it.
# The global -Wall -Wextra stays until every server/ target calls it too.
include(${PROJECT_SOURCE_DIR}/cmake/EcasoWarnings.cmake)
add_compile_options(-Wall -Wextra)

# AddressSanitizer + UndefinedBehaviorSanitizer over everything (scripts/test builds build-asan with
# it). UB is fatal (no recovery); leaks in third-party code are suppressed by name in
# tests/sanitizers/lsan.supp, which ctest passes through LSAN_OPTIONS.
option(ECASO_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# The default per-step wall-clock guard (10 tau) is multiplied by this in a sanitizer build, where
# code runs several times slower, so that the guard stays a safety net there too and results stay
# reproducible. An explicit planner.step_time_limit is never scaled. 1 in a normal build.
set(ECASO_STEP_GUARD_SCALE "" CACHE STRING "Multiplier of the default step guard (default: 20 with ECASO_SANITIZE, else 1)")
if(ECASO_STEP_GUARD_SCALE STREQUAL "")
  if(ECASO_SANITIZE)
    set(ECASO_STEP_GUARD_SCALE_VALUE 20)
  else()
    set(ECASO_STEP_GUARD_SCALE_VALUE 1)
  endif()
else()
  set(ECASO_STEP_GUARD_SCALE_VALUE ${ECASO_STEP_GUARD_SCALE})
endif()
if(ECASO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer harnesses in fuzz/ (clang only). Everything is built with coverage instrumentation.
option(ECASO_FUZZ "Build the libFuzzer harnesses (clang, implies -fsanitize=fuzzer-no-link)" OFF)
if(ECASO_FUZZ)
  if(NOT ECASO_BUILD_SERVER)
    message(FATAL_ERROR "ECASO_FUZZ needs ECASO_BUILD_SERVER: the harnesses drive the service")
  endif()
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ECASO_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(engine)
if(ECASO_BUILD_SERVER)
  add_subdirectory(render)
  add_subdirectory(server)
endif()
if(ECASO_FUZZ)
  add_subdirectory(fuzz)
endif()
include(${PROJECT_SOURCE_DIR}/cmake/EcasoPackage.cmake)
if(ECASO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  # examples/embed built against ecaso::engine installed in a temporary prefix (tests/embed_example.cmake).
  add_test(NAME EmbedExample.BuildsAgainstInstalledPackage
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/embed-example -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -DSANITIZE=${ECASO_SANITIZE}
                   -P ${PROJECT_SOURCE_DIR}/tests/embed_example.cmake)
  set_tests_properties(EmbedExample.BuildsAgainstInstalledPackage PROPERTIES TIMEOUT 300)
  # The engine built alone, without render, server or Bonmin. A build-configuration check, so the
  # sanitizer build (slower by far to compile) leaves it to the Release stage.
  if(NOT ECASO_SANITIZE)
    add_test(NAME EmbedExample.BuildsAgainstAnEngineOnlyInstall
             COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DENGINE_ONLY=ON
                     -DWORK_DIR=${PROJECT_BINARY_DIR}/embed-engine-only -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                     -DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -P ${PROJECT_SOURCE_DIR}/tests/embed_example.cmake)
    set_tests_properties(EmbedExample.BuildsAgainstAnEngineOnlyInstall PROPERTIES TIMEOUT 900)
  endif()
endif()
if(ECASO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
