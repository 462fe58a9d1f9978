# A program of a researcher's own that uses the installed ECASO library:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=<prefix where ecaso is installed>
cmake_minimum_required(VERSION 3.25)
project(ecaso_embed LANGUAGES CXX)

find_package(ecaso 0.1 REQUIRED)

add_executable(ecaso_embed main.cpp)
target_compile_features(ecaso_embed PRIVATE cxx_std_20)
target_link_libraries(ecaso_embed PRIVATE ecaso::engine ecaso::render)
