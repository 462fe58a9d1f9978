# Pictures: the offscreen-rendered mission PNG (OSMesa) and the experiment plots (PLplot).
file(GLOB ECASO_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ecaso_render STATIC ${ECASO_RENDER_SOURCES})
target_include_directories(ecaso_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(ecaso_render PRIVATE GL_GLEXT_PROTOTYPES
                           ECASO_FONT_PATH="/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
target_link_libraries(ecaso_render PUBLIC ecaso_engine
                                   PRIVATE ${OSMESA_LIBRARY} PkgConfig::FREETYPE PkgConfig::LIBPNG
                                           PkgConfig::PLPLOT Threads::Threads)
