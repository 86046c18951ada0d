# FindBuDDy: BuDDy 2.4 from Debian's libbdd-dev, which ships neither a CMake
# config nor a pkg-config file. Defines the imported target buddy::buddy.
# The shared library is required: the engine must be the only BuDDy instance in
# the process, and plugins share it through the engine.
find_path(BUDDY_INCLUDE_DIR bdd.h)
find_library(BUDDY_LIBRARY NAMES libbdd.so bdd)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(BuDDy REQUIRED_VARS BUDDY_LIBRARY BUDDY_INCLUDE_DIR)

if(BuDDy_FOUND AND NOT TARGET buddy::buddy)
  add_library(buddy::buddy UNKNOWN IMPORTED)
  set_target_properties(buddy::buddy PROPERTIES
    IMPORTED_LOCATION "${BUDDY_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${BUDDY_INCLUDE_DIR}")
endif()
mark_as_advanced(BUDDY_INCLUDE_DIR BUDDY_LIBRARY)
