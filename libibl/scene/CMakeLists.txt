# ibl::scene: the scene file, meshes (shapes, glTF, OBJ), materials and the
# product plan (which maps a scene's materials need, computed through ibl::ibl).
file(GLOB IBL_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB IBL_SCENE_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/scene/*.h)
file(GLOB IBL_SCENE_PRIVATE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
# tinygltf (glTF 2.0; Debian builds it against its stb and nlohmann-json) and tinyobjloader:
# Debian packages, well-kept loaders; nothing to write by hand.
find_package(TinyGLTF CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)

add_library(ibl_scene ${IBL_SCENE_SOURCES} ${IBL_SCENE_PUBLIC_HEADERS} ${IBL_SCENE_PRIVATE_HEADERS})
add_library(ibl::scene ALIAS ibl_scene)
target_include_directories(ibl_scene
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/libibl/src)
target_compile_options(ibl_scene PRIVATE ${IBL_WARNINGS})
target_link_libraries(ibl_scene
  PUBLIC ibl::ibl glm::glm
  PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json TBB::tbb)
set_target_properties(ibl_scene PROPERTIES EXPORT_NAME scene OUTPUT_NAME ibl_scene PUBLIC_HEADER "${IBL_SCENE_PUBLIC_HEADERS}"
  VERSION ${PROJECT_VERSION})
install(TARGETS ibl_scene EXPORT iblTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ibl/scene)
