# ibl::reference: the CPU reference renderer of `ibl render --reference`
# (the scene of ibl::scene ray-cast with Embree, shaded with ibl's integrators).
# Embree 3 (Debian's libembree-dev): a well-kept BVH and ray kernel; nothing
# to write by hand.
find_package(embree 3 CONFIG REQUIRED)
file(GLOB IBL_REF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB IBL_REF_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/ibl/reference/*.h)

add_library(ibl_reference ${IBL_REF_SOURCES} ${IBL_REF_PUBLIC_HEADERS})
add_library(ibl::reference ALIAS ibl_reference)
target_include_directories(ibl_reference
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(ibl_reference PRIVATE ${IBL_WARNINGS})
target_link_libraries(ibl_reference PUBLIC ibl::scene ibl::ibl glm::glm PRIVATE embree TBB::tbb)
set_target_properties(ibl_reference PROPERTIES EXPORT_NAME reference OUTPUT_NAME ibl_reference PUBLIC_HEADER "${IBL_REF_PUBLIC_HEADERS}"
  VERSION ${PROJECT_VERSION})
install(TARGETS ibl_reference EXPORT iblTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ibl/reference)
