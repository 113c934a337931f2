# Python extension touchless._core (scikit-build-core, SKBUILD; or TOUCHLESS_BUILD_PYTHON beside the tests).
find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

python_add_library(_core MODULE module.cpp mass.cpp msm.cpp nbody.cpp optimizer.cpp scenario.cpp simulate.cpp charging.cpp tractor.cpp tabulated.cpp WITH_SOABI)
target_link_libraries(_core PRIVATE pybind11::headers touchless::touchless)
target_compile_options(_core PRIVATE -Wall -Wextra)
set_target_properties(_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(_core PRIVATE TOUCHLESS_VERSION="${PROJECT_VERSION}")

install(TARGETS _core DESTINATION touchless)
