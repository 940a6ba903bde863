# Sparse symmetric indefinite LDL^T with inertia for interior-point KKT systems (SuiteSparse's
# AMD order), behind MA27-compatible entry points that Ipopt's linear-solver loader accepts
# (LSL_setMA27).
find_path(AMD_INCLUDE_DIR amd.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(AMD_LIBRARY amd REQUIRED)
add_library(narrate_kkt STATIC src/ldl_core.cpp src/ipopt_ma27.cpp)
target_include_directories(narrate_kkt PUBLIC include PRIVATE src)
target_include_directories(narrate_kkt SYSTEM PRIVATE ${AMD_INCLUDE_DIR})
target_link_libraries(narrate_kkt PRIVATE PkgConfig::IPOPT ${AMD_LIBRARY} spdlog::spdlog
                                          narrate_warnings)
