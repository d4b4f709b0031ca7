# ibl::gl: the offscreen OpenGL 4.5 renderer (OSMesa). It draws what ibl::ibl
# and ibl::scene computed; shaders are files in shaders/, embedded at build
# time (cmake/embed_shaders.cmake) into a generated source.
file(GLOB IBL_GL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB IBL_GL_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/gl/*.h)
file(GLOB IBL_GL_PRIVATE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
file(GLOB IBL_GL_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl)

set(_embedded ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
add_custom_command(OUTPUT ${_embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_embedded} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/shaders
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${IBL_GL_SHADERS} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders")

add_library(ibl_gl ${IBL_GL_SOURCES} ${_embedded} ${IBL_GL_PUBLIC_HEADERS} ${IBL_GL_PRIVATE_HEADERS})
add_library(ibl::gl ALIAS ibl_gl)
target_include_directories(ibl_gl
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(ibl_gl PRIVATE ${IBL_WARNINGS})
# Never libGL (OpenGL::GL) in the same binary: GL calls then silently do nothing.
# OSMesa is opened at run time (src/gl_api.h: linking it cost every command ~0.1 s of start-up);
# its headers come from libosmesa6-dev.
target_link_libraries(ibl_gl PUBLIC ibl::ibl ibl::scene PRIVATE TBB::tbb ${CMAKE_DL_LIBS})
target_include_directories(ibl_gl PRIVATE ${OSMESA_INCLUDE_DIRS})
set_target_properties(ibl_gl PROPERTIES EXPORT_NAME gl PUBLIC_HEADER "${IBL_GL_PUBLIC_HEADERS}" VERSION ${PROJECT_VERSION})
install(TARGETS ibl_gl EXPORT iblTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ibl/gl)
