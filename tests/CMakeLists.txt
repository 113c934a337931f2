find_package(Catch2 2 REQUIRED)
include(${Catch2_DIR}/Catch.cmake)

# Catch2's main, compiled once.
add_library(touchless_catch_main STATIC catch_main.cpp)
target_link_libraries(touchless_catch_main PUBLIC Catch2::Catch2)

function(touchless_add_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE touchless::touchless touchless_catch_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endfunction()

touchless_add_test(test_msm)
touchless_add_test(test_msm_nbody)  # the N-body MSM, Basilisk's form (docs/basilisk.md)
touchless_add_test(test_mass)
touchless_add_test(test_attitude)
touchless_add_test(test_orbit)
touchless_add_test(test_control)
touchless_add_test(test_errors)
touchless_add_test(test_optimizer)
touchless_add_test(test_simulator)
touchless_add_test(test_edge_cases)
touchless_add_test(test_fields)  # the field lists of fields.hpp
touchless_add_test(test_interaction)
touchless_add_test(test_scenario)
touchless_add_test(test_geometry)
touchless_add_test(test_fuzz_regressions)
touchless_add_test(test_charging)  # charging dynamics, docs/charging.md
touchless_add_test(test_charging_loop)  # charging in the event loop, docs/charging.md "In the engine"
touchless_add_test(test_tractor)  # the electrostatic tractor, docs/tractor.md
touchless_add_test(test_mission)  # a removal: the detumble engine, then the tug (docs/tractor.md §3.3)
touchless_add_test(test_sensing)  # the controller's potential readings, docs/charging.md §11
touchless_add_test(test_integrator)  # Lawson-DP5 against tight solutions (docs/model.md §8)
touchless_add_test(test_potential_law)  # the potential-law seam, hysteresis, keep-out (docs/model.md §10)
touchless_add_test(test_guidance)  # the held guidance in the event loop (docs/model.md §10.5)
touchless_add_test(test_target_orbit)  # the target's absolute orbit block (Scenario::target_orbit)
touchless_add_test(test_tabulated)  # tabulated interactions (docs/fields.md "Tabulated interactions")

# The paper presets are run once and shared by all its cases: one ctest entry, not one per case.
add_executable(test_paper test_paper.cpp)
target_link_libraries(test_paper PRIVATE touchless::touchless touchless_catch_main)
add_test(NAME test_paper COMMAND test_paper)  # presets over 240 h and the docs/model.md claims

# Heap-allocation proof: this executable instantiates the MSM templates itself (and compiles
# the Lawson-DP5 integrator, whose steps it runs under the check), with
# Eigen's runtime malloc check on and eigen_assert throwing, and does not link the
# precompiled instantiations (which are built without the check).
add_executable(test_no_malloc test_no_malloc.cpp ${CMAKE_SOURCE_DIR}/src/mass.cpp ${CMAKE_SOURCE_DIR}/src/charging.cpp
                              ${CMAKE_SOURCE_DIR}/src/lawson.cpp ${CMAKE_SOURCE_DIR}/src/tabulated.cpp)
target_link_libraries(test_no_malloc PRIVATE touchless::core touchless_catch_main)
target_compile_definitions(test_no_malloc PRIVATE TOUCHLESS_NO_EXTERN_TEMPLATES EIGEN_RUNTIME_NO_MALLOC)
catch_discover_tests(test_no_malloc TEST_PREFIX "test_no_malloc: ")
