cmake_minimum_required(VERSION 3.18)
project(touchless VERSION 0.1.0 DESCRIPTION "Touchless electrostatic detumble simulation" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(TOUCHLESS_BUILD_TESTS "Build the Catch2 test suite" ON)
option(TOUCHLESS_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(TOUCHLESS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TOUCHLESS_FUZZ "Build the libFuzzer targets (clang; ASan + UBSan) instead of tests and benchmarks" OFF)
# The extension next to the tests in one tree (the sanitized CI builds: .ci/sanitize.sh builds the
# library once for ctest and for the Python suite of .ci/sanitize-python.sh).
option(TOUCHLESS_BUILD_PYTHON "Build the Python extension touchless._core with the tests" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(NLopt REQUIRED)

if(TOUCHLESS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TOUCHLESS_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Everything instrumented for coverage and the sanitizers; the fuzz executables link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all -g
                      -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/coverage-ignorelist.txt)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TOUCHLESS_SANITIZE)
  # -O1 -g1 (line tables) after the build type's flags: the sanitizers' advice, and the
  # sanitized build's cost. src/simulator.cpp took 387 s at -O2 -g and 134 s at -O1 -g1.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Header-only engine: include/touchless/*.hpp (+ .hxx definitions, .txx extern templates).
add_library(touchless_core INTERFACE)
add_library(touchless::core ALIAS touchless_core)
target_include_directories(touchless_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(touchless_core INTERFACE Eigen3::Eigen)
target_compile_features(touchless_core INTERFACE cxx_std_17)

# Compiled part: explicit instantiations and non-template code.
file(GLOB TOUCHLESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(touchless STATIC ${TOUCHLESS_SOURCES})
add_library(touchless::touchless ALIAS touchless)
target_link_libraries(touchless PUBLIC touchless::core SUNDIALS::cvode_shared SUNDIALS::arkode_shared
                                       SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
                                       SUNDIALS::sunlinsoldense_shared NLopt::nlopt)
# No errno from sqrt/exp in the hot path (nothing reads errno); lets sqrt inline.
target_compile_options(touchless PRIVATE -Wall -Wextra -fno-math-errno)
if(TOUCHLESS_FUZZ)
  # The integrator's right-hand side (instantiated in simulator.cpp) spends most of a
  # fuzz_simulate execution in libFuzzer's comparison hooks on Eigen's fixed-size loop counters
  # (57% of the time, perf): that file keeps edge coverage but not comparison tracing. The same
  # for the integrators' step loops (lawson.cpp, integrator.cpp: 45% of the time after
  # Lawson-DP5 became the default).
  set_source_files_properties(src/simulator.cpp src/lawson.cpp src/integrator.cpp
                              PROPERTIES COMPILE_OPTIONS -fno-sanitize-coverage=trace-cmp)
endif()

if(SKBUILD)
  add_subdirectory(bindings)
  # Third-party license texts travel in the wheel, in touchless/_third_party_licenses/
  # (docs/engine.md, "Licenses"): those of the shared libraries `auditwheel repair` copies into
  # touchless.libs/ (SUNDIALS' CVODE and ARKODE, NLopt: Debian's copyright files of the packages
  # that ship them, and the LGPL-2.1 text NLopt's file names for its Luksan part), and those of
  # the header-only libraries compiled into _core (Eigen: Debian's copyright file, with the
  # MPL-2.0 text; pybind11: its LICENSE). One not found warns and is left out.
  set(_tl_dest touchless/_third_party_licenses)
  set(_tl_readme "")
  macro(_tl_license name)  # ARGN: globs, the first that matches is installed as `name`
    set(_tl_found "")
    foreach(_tl_glob ${ARGN})
      file(GLOB _tl_match ${_tl_glob})
      if(_tl_match AND NOT _tl_found)
        list(GET _tl_match 0 _tl_found)
      endif()
    endforeach()
    if(_tl_found)
      install(FILES ${_tl_found} DESTINATION ${_tl_dest} RENAME ${name})
      # A file of the build environment (pip's temporary one) is named by its distribution.
      string(REGEX MATCH "[^/]+\\.dist-info/.*" _tl_from "${_tl_found}")
      if(NOT _tl_from)
        set(_tl_from "${_tl_found}")
      endif()
      string(APPEND _tl_readme "  ${name}, copied from ${_tl_from}\n")
    else()
      message(WARNING "third-party license text ${name} not found (${ARGN}): the wheel lacks it")
    endif()
  endmacro()
  get_filename_component(_tl_pybind11_site "${pybind11_DIR}/../../../.." ABSOLUTE)
  string(APPEND _tl_readme "Shared libraries in touchless.libs/ (next to this package):\n"
                           "libsundials_cvode, libsundials_arkode (SUNDIALS):\n")
  _tl_license(SUNDIALS-copyright /usr/share/doc/libsundials-cvode[0-9]*/copyright)
  string(APPEND _tl_readme "libnlopt (NLopt; LGPL-2.1 is the text its copyright file names for src/algs/luksan/*):\n")
  _tl_license(NLopt-copyright /usr/share/doc/libnlopt[0-9]*/copyright)
  _tl_license(LGPL-2.1 /usr/share/common-licenses/LGPL-2.1)
  string(APPEND _tl_readme "Header-only libraries compiled into touchless/_core:\n"
                           "Eigen ${Eigen3_VERSION} (mostly MPL-2.0, as its file says; its source: Debian's libeigen3-dev or eigen.tuxfamily.org):\n")
  _tl_license(Eigen-copyright /usr/share/doc/libeigen3-dev/copyright)
  string(APPEND _tl_readme "pybind11:\n")
  _tl_license(pybind11-LICENSE ${_tl_pybind11_site}/pybind11-*.dist-info/licenses/LICENSE
                               ${_tl_pybind11_site}/pybind11-*.dist-info/LICENSE /usr/share/doc/pybind11-dev/copyright)
  string(APPEND _tl_readme "touchless itself: BSD-3-Clause, LICENSE in the package's .dist-info/licenses/.\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/third_party_licenses/README "${_tl_readme}")
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/third_party_licenses/README DESTINATION ${_tl_dest})
elseif(TOUCHLESS_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  if(TOUCHLESS_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(TOUCHLESS_BUILD_BENCHMARKS)
    enable_testing()
    add_subdirectory(benchmarks)
  endif()
  if(TOUCHLESS_BUILD_PYTHON)
    add_subdirectory(bindings)
  endif()
endif()
