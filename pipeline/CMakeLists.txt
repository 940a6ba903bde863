# DDS-free core libraries of the method. Nothing here includes Fast DDS headers.
add_subdirectory(core)
add_subdirectory(symbolic)
add_subdirectory(dialect)
add_subdirectory(kkt)
add_subdirectory(mpc)
add_subdirectory(tracker)
add_subdirectory(language)
add_subdirectory(episode)
