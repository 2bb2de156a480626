# `cmake --install BUILD --prefix P` lays out what a studio consumes:
#   P/include/excellgen/*.h                  the public C headers (nothing internal)
#   P/lib/libexcellgen.a                     the runtime (excellgen::runtime)
#   P/lib/libexcellgen.so.MAJOR.MINOR        with -DEXG_BUILD_SHARED=ON (excellgen::runtime_shared)
#   P/lib/libexcellgen_tools.a               the headless host and reference tools (excellgen::headless)
#   P/lib/cmake/excellgen/                   excellgenConfig.cmake, version file, imported targets
#   P/lib/pkgconfig/excellgen.pc             the same for pkg-config (static: pkg-config --static)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(EXG_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/excellgen)

set(EXG_PUBLIC_HEADERS ${PROJECT_SOURCE_DIR}/sdk/include/excellgen/excellgen.h
    ${PROJECT_SOURCE_DIR}/sdk/include/excellgen/excellgen_version.h)
if(EXG_WITH_VULKAN)
  list(APPEND EXG_PUBLIC_HEADERS ${PROJECT_SOURCE_DIR}/sdk/include/excellgen/excellgen_vulkan.h
       ${PROJECT_SOURCE_DIR}/sdk/include/excellgen/excellgen_headless.h)
endif()
install(FILES ${EXG_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/excellgen)

set(EXG_INSTALL_TARGETS exg_runtime exg_reference)
if(EXG_BUILD_SHARED)
  list(APPEND EXG_INSTALL_TARGETS exg_runtime_shared)
endif()
install(TARGETS ${EXG_INSTALL_TARGETS} EXPORT excellgenTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT excellgenTargets NAMESPACE excellgen:: DESTINATION ${EXG_INSTALL_CMAKEDIR})

set(EXG_PACKAGE_WITH_VULKAN ${EXG_WITH_VULKAN})
set(EXG_PACKAGE_WITH_SHARED ${EXG_BUILD_SHARED})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/excellgenConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/package/excellgenConfig.cmake
                              INSTALL_DESTINATION ${EXG_INSTALL_CMAKEDIR})
# 0.x releases: a minor version may change the API, so only the same minor is compatible.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/package/excellgenConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/package/excellgenConfig.cmake ${CMAKE_BINARY_DIR}/package/excellgenConfigVersion.cmake
        DESTINATION ${EXG_INSTALL_CMAKEDIR})

# pkg-config, relocatable: the prefix is found from the .pc file's own folder.
file(RELATIVE_PATH EXG_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(${CMAKE_CURRENT_LIST_DIR}/excellgen.pc.in ${CMAKE_BINARY_DIR}/package/excellgen.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/package/excellgen.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
