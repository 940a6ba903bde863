# MCAP bags (https://mcap.dev/spec): our own writer and reader; zstd for the chunks (libzstd),
# the CRC-32 our own. No zstd in the public header.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(narrate_mcap STATIC src/crc32.cpp src/writer.cpp src/reader.cpp)
target_include_directories(narrate_mcap PUBLIC include)
# narrate_core is public: the writer and the reader throw its InputError.
target_link_libraries(narrate_mcap PUBLIC narrate_core PRIVATE PkgConfig::ZSTD narrate_warnings)
