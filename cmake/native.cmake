# The compiled control step, ffct._native_ext: nanobind bindings over a C++ step on the
# Pinocchio library that the libpinocchio wheel ships (headers, libpinocchio_default and
# the CMake package under site-packages/cmeel.prefix). Any missing piece sets
# FFCT_NATIVE_REASON and returns: the package then builds pure Python.

function(ffct_add_native)
  find_package(Python 3.10 COMPONENTS Interpreter Development.Module)
  if(NOT Python_FOUND)
    set(FFCT_NATIVE_REASON "Python development headers were not found" PARENT_SCOPE)
    return()
  endif()

  # Where the build environment's wheels put their CMake packages.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c [=[
import importlib.metadata as md
import nanobind, numpy
print(md.version("libpinocchio"))
print(md.distribution("libpinocchio").locate_file("cmeel.prefix"))
print(nanobind.cmake_dir())
print(numpy.get_include())
]=]
    OUTPUT_VARIABLE _ffct_paths RESULT_VARIABLE _ffct_rc ERROR_VARIABLE _ffct_err
    OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _ffct_rc EQUAL 0)
    string(STRIP "${_ffct_err}" _ffct_err)
    string(REGEX REPLACE ".*\n" "" _ffct_err "${_ffct_err}")
    set(FFCT_NATIVE_REASON "build requirement missing (${_ffct_err})" PARENT_SCOPE)
    return()
  endif()
  string(REPLACE "\n" ";" _ffct_paths "${_ffct_paths}")
  list(GET _ffct_paths 0 _pin_version)
  list(GET _ffct_paths 1 _cmeel_prefix)
  list(GET _ffct_paths 2 _nanobind_dir)
  list(GET _ffct_paths 3 _numpy_include)
  list(APPEND CMAKE_PREFIX_PATH "${_cmeel_prefix}")

  set(Boost_NO_WARN_NEW_VERSIONS ON)  # FindBoost predates the Boost of the cmeel wheels
  find_package(pinocchio CONFIG QUIET)
  if(NOT pinocchio_FOUND OR NOT TARGET pinocchio::pinocchio_default)
    set(FFCT_NATIVE_REASON "Pinocchio's CMake package was not found under ${_cmeel_prefix}"
        PARENT_SCOPE)
    return()
  endif()
  # Boost.Python reads the pin.Model object that the Python side holds (same registry as
  # pinocchio's own bindings: the same libboost_python of the cmeel prefix).
  set(Boost_USE_DEBUG_RUNTIME OFF)  # FindBoost (run by pinocchioConfig) defaults it to ON
  find_package(boost_python CONFIG QUIET)
  if(NOT TARGET Boost::python)
    set(FFCT_NATIVE_REASON "Boost.Python was not found under ${_cmeel_prefix}" PARENT_SCOPE)
    return()
  endif()
  find_package(nanobind CONFIG QUIET PATHS "${_nanobind_dir}" NO_DEFAULT_PATH)
  if(NOT nanobind_FOUND)
    set(FFCT_NATIVE_REASON "nanobind was not found" PARENT_SCOPE)
    return()
  endif()

  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)

  # Four translation units include Pinocchio (model.cpp with Boost.Python, rows.cpp,
  # step.cpp, and the closed loop's loop.cpp), each instantiating a part of it; the
  # solvers and the loop's forward dynamics (tree.cpp) need Eigen only and the bindings
  # (module.cpp, batch.cpp) nanobind and numpy only.
  nanobind_add_module(_native_ext NB_STATIC NOMINSIZE
    src/native/module.cpp src/native/step.cpp src/native/rows.cpp src/native/model.cpp
    src/native/solve.cpp src/native/hub.cpp src/native/wrenches.cpp src/native/loop.cpp
    src/native/batch.cpp src/native/tree.cpp)
  # With Ninja (scikit-build's generator), ffct's own translation units compile one at a
  # time (the Pinocchio ones take about 1.0-1.4 GB each) while nanobind's small ones use
  # the other job: the build's peak memory stays that of one unit (benchmarks/bench_build.py).
  set_property(GLOBAL APPEND PROPERTY JOB_POOLS ffct_units=1)
  set_property(TARGET _native_ext PROPERTY JOB_POOL_COMPILE ffct_units)
  target_include_directories(_native_ext PRIVATE src/native "${_numpy_include}")
  target_link_libraries(_native_ext PRIVATE pinocchio::pinocchio_default
                        Boost::python)
  # small products (a 6 x 7 arm block, a 12 x 14 generalized Jacobian) coefficient-wise, not
  # through the packing GEMM kernel, which costs more than the arithmetic at these sizes
  target_compile_definitions(_native_ext PRIVATE FFCT_PINOCCHIO_VERSION="${_pin_version}"
                             EIGEN_GEMM_TO_COEFFBASED_THRESHOLD=64)
  # At run time libpinocchio and libboost_python are those of the installed cmeel prefix,
  # a sibling of the ffct package in site-packages (wheel and editable installs alike).
  set_target_properties(_native_ext PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
  install(TARGETS _native_ext LIBRARY DESTINATION ffct)

  set(FFCT_PINOCCHIO_VERSION "${_pin_version}" PARENT_SCOPE)
  message(STATUS "ffct: compiled step against libpinocchio ${_pin_version} (${_cmeel_prefix})")
endfunction()
