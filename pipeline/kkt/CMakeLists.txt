# Sparse symmetric indefinite LDL^T with inertia for interior-point KKT systems, and its
# MA27-compatible entry points that Ipopt's linear-solver loader accepts (LSL_setMA27).
add_library(narrate_kkt STATIC src/ldl_core.cpp src/sparse_ldl.cpp src/ipopt_ma27.cpp)
target_include_directories(narrate_kkt PUBLIC include PRIVATE src)
target_link_libraries(narrate_kkt PRIVATE PkgConfig::IPOPT narrate_warnings)
