cmake_minimum_required(VERSION 3.22)
project(narrate VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings as errors on our own code only (generated IDL code gets its own, laxer target).
add_library(narrate_warnings INTERFACE)
target_compile_options(narrate_warnings INTERFACE -Wall -Wextra -Werror)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string at -O3 (GCC PR105329).
  target_compile_options(narrate_warnings INTERFACE -Wno-restrict)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)  # launch files (components/launch)
find_package(SQLite3 REQUIRED)  # bags (components/introspect)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(OROCOS_KDL REQUIRED IMPORTED_TARGET orocos-kdl)

enable_testing()
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# Dependency direction: components -> {pipeline, perception, sim} -> idl types.
add_subdirectory(idl)
add_subdirectory(pipeline)
add_subdirectory(perception)
add_subdirectory(sim)
add_subdirectory(prompts)
add_subdirectory(components)
add_subdirectory(tests)
