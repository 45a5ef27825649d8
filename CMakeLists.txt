cmake_minimum_required(VERSION 3.18)
# No language at first: without a C++ compiler, or without Pinocchio's CMake package,
# the wheel is pure Python (the numpy/scipy path) and still builds and installs.
project(ffct LANGUAGES NONE)
install(DIRECTORY urdf/ DESTINATION ffct/urdf FILES_MATCHING PATTERN "*.urdf" PATTERN "README.md")

option(FFCT_NATIVE "Build the compiled control step ffct._native_ext (falls back to pure Python)" ON)

# Why the extension was not built; empty when it was. Written into ffct/_native_build.py,
# which ffct/_native.py reads before it tries to import the extension.
set(FFCT_NATIVE_REASON "")
set(FFCT_PINOCCHIO_VERSION "")

if(NOT FFCT_NATIVE)
  set(FFCT_NATIVE_REASON "the package was built with FFCT_NATIVE=OFF")
else()
  include(CheckLanguage)
  check_language(CXX)
  if(NOT CMAKE_CXX_COMPILER)
    set(FFCT_NATIVE_REASON "no C++ compiler was found when the package was built")
  endif()
endif()

if(FFCT_NATIVE_REASON STREQUAL "")
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  enable_language(CXX)
  include(cmake/native.cmake)
  ffct_add_native()  # sets FFCT_NATIVE_REASON on failure
endif()

if(FFCT_NATIVE_REASON STREQUAL "")
  set(FFCT_NATIVE_BUILT "True")
else()
  set(FFCT_NATIVE_BUILT "False")
  message(WARNING "ffct: building without the compiled step: ${FFCT_NATIVE_REASON}")
endif()
configure_file(cmake/native_build.py.in ${CMAKE_CURRENT_BINARY_DIR}/_native_build.py @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_native_build.py DESTINATION ffct)
