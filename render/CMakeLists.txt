# Pictures: the offscreen-rendered mission PNG and GIF (OSMesa) and the experiment plots (PLplot).
# Installed as ecaso::render.
add_library(ecaso_render STATIC
  src/legend_placement.cpp
  src/fleet_conflicts.cpp
  src/mission_animation.cpp
  src/mission_canvas.cpp
  src/mission_html.cpp
  src/mission_caption.cpp
  src/mission_gl_context.cpp
  src/mission_layout.cpp
  src/mission_options.cpp
  src/mission_png.cpp
  src/mission_png_encode.cpp
  src/mission_scene.cpp
  src/mission_text.cpp
  src/mission_theme.cpp
  src/obstacle_geometry.cpp
  src/plot_figure.cpp
  src/polygon_fill.cpp)
add_library(ecaso::render ALIAS ecaso_render)
set_target_properties(ecaso_render PROPERTIES EXPORT_NAME render)
target_include_directories(ecaso_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# The mission PNG's labels are set in this TrueType font (and its -Bold sibling when present).
# Default: what fontconfig resolves "DejaVu Sans" to on the build machine. Only DejaVu Sans itself
# is accepted there (fc-match falls back to any font): the published figures are set in it.
if(NOT ECASO_FONT_PATH)
  find_program(ECASO_FC_MATCH fc-match)
  if(ECASO_FC_MATCH)
    execute_process(COMMAND ${ECASO_FC_MATCH} -f "%{file}" "DejaVu Sans:style=Book"
                    OUTPUT_VARIABLE ECASO_FONT_MATCH RESULT_VARIABLE ECASO_FC_RESULT
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
  endif()
  if(NOT ECASO_FC_MATCH OR NOT ECASO_FC_RESULT EQUAL 0 OR NOT ECASO_FONT_MATCH MATCHES "DejaVuSans\\.ttf$")
    message(FATAL_ERROR "render: fontconfig finds no DejaVu Sans (install fontconfig and fonts-dejavu-core, "
                        "see scripts/install-deps) or pass -DECASO_FONT_PATH=/path/to/a/font.ttf")
  endif()
  set(ECASO_FONT_PATH "${ECASO_FONT_MATCH}" CACHE FILEPATH "TrueType font of the mission PNG's labels")
endif()
if(NOT EXISTS "${ECASO_FONT_PATH}")
  message(FATAL_ERROR "render: ECASO_FONT_PATH ${ECASO_FONT_PATH} does not exist")
endif()
message(STATUS "render: labels in ${ECASO_FONT_PATH}")

target_compile_definitions(ecaso_render PRIVATE GL_GLEXT_PROTOTYPES ECASO_FONT_PATH="${ECASO_FONT_PATH}")
target_link_libraries(ecaso_render PUBLIC ecaso_engine
                                   PRIVATE ${OSMESA_LIBRARY} PkgConfig::GLU PkgConfig::FREETYPE PkgConfig::LIBPNG PkgConfig::GIFLIB
                                           PkgConfig::PLPLOT Threads::Threads)
# Header-only: the replay page's JSON; nothing of it reaches the installed interface.
target_link_libraries(ecaso_render PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
ecaso_warnings(ecaso_render)
