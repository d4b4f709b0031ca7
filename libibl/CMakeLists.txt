# ibl::core: layouts, conversion, filters, SH, sampling, integrators,
# synthesis, comparison. GLM and TBB only; takes and returns ibl::Image.
# ibl::io: files (OpenEXR through its own API; every other format through
# the OpenImageIO plugin libibl_oiio.so, opened on first use) and colour
# (OpenColorIO). ibl::ibl: both, the umbrella target.
# bake.cpp: the engine recipes of `ibl bake` name file formats and write options (io.h)
set(IBL_IO_SOURCES io.cpp color.cpp header_sizes.cpp exr_codec.cpp exr_mips.cpp gpu_codec.cpp gpu_read.cpp codec_common.cpp bake.cpp)
file(GLOB IBL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB IBL_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/*.h)
file(GLOB IBL_PRIVATE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
list(TRANSFORM IBL_IO_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/)
list(REMOVE_ITEM IBL_SOURCES ${IBL_IO_SOURCES})
set(IBL_IO_PUBLIC_HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/io.h ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/ibl.h
                          ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/bake.h)
list(REMOVE_ITEM IBL_PUBLIC_HEADERS ${IBL_IO_PUBLIC_HEADERS})

add_library(ibl_core ${IBL_SOURCES} ${IBL_PUBLIC_HEADERS} ${IBL_PRIVATE_HEADERS})
add_library(ibl::core ALIAS ibl_core)
target_include_directories(ibl_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(ibl_core PRIVATE ${IBL_WARNINGS})
target_link_libraries(ibl_core PUBLIC glm::glm PRIVATE TBB::tbb)
set_target_properties(ibl_core PROPERTIES EXPORT_NAME core PUBLIC_HEADER "${IBL_PUBLIC_HEADERS}" VERSION ${PROJECT_VERSION})

# The OpenImageIO plugin: a module opened with dlopen, never linked. It
# takes ibl::core's stateless helpers (Image, layout names) as a copy of its
# own; every stateful service (memory budget, temporary files) is io.cpp's,
# reached through codec.h's CodecHost.
add_library(ibl_oiio MODULE io_oiio/oiio_codec.cpp src/codec_common.cpp)
target_include_directories(ibl_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(ibl_oiio PRIVATE ${IBL_WARNINGS})
target_link_libraries(ibl_oiio PRIVATE ibl_core OpenImageIO::OpenImageIO)
set_target_properties(ibl_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(ibl_oiio PRIVATE -Wl,-Bsymbolic -Wl,--exclude-libs,ALL)

add_library(ibl_io ${IBL_IO_SOURCES} ${IBL_IO_PUBLIC_HEADERS})
add_library(ibl::io ALIAS ibl_io)
target_include_directories(ibl_io
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(ibl_io PRIVATE ${IBL_WARNINGS})
target_link_libraries(ibl_io
  PUBLIC ibl_core
  PRIVATE Imath::Imath OpenEXR::OpenEXR PkgConfig::OCIO TBB::tbb ${CMAKE_DL_LIBS})
target_compile_definitions(ibl_io PRIVATE
  IBL_VERSION="${PROJECT_VERSION}"
  IBL_OIIO_PLUGIN_BUILD_PATH="$<TARGET_FILE:ibl_oiio>"
  IBL_OIIO_PLUGIN_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/ibl/$<TARGET_FILE_NAME:ibl_oiio>")
add_dependencies(ibl_io ibl_oiio)
set_target_properties(ibl_io PROPERTIES EXPORT_NAME io PUBLIC_HEADER "${IBL_IO_PUBLIC_HEADERS}" VERSION ${PROJECT_VERSION})

add_library(ibl INTERFACE)
add_library(ibl::ibl ALIAS ibl)
target_link_libraries(ibl INTERFACE ibl_core ibl_io)

install(TARGETS ibl_core ibl_io ibl EXPORT iblTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ibl)
install(TARGETS ibl_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/ibl)
install(EXPORT iblTargets NAMESPACE ibl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ibl)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/iblConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/iblConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ibl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/iblConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/iblConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/iblConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ibl)

# The front end's modules (arrows one way: scene -> ibl, gl -> scene -> ibl,
# reference -> scene -> ibl; gl and reference never see each other).
add_subdirectory(scene)
add_subdirectory(reference)
if(IBL_BUILD_GL)
  add_subdirectory(gl)
endif()
