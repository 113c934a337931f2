# Google Benchmark executables (Debian libbenchmark-dev 1.7). Each is also registered with
# ctest as a smoke run: every benchmark once, one iteration (--benchmark_min_time=0 is a
# plain number of seconds in 1.7; 0 stops after the first iteration).
#
# Full measurement:
#   build-bench/benchmarks/bench_msm --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)

# -march=native for the whole project (library, tests, benchmarks): not portable, OFF by
# default. It is put on touchless_core, whose usage requirements every target inherits,
# because Eigen's fixed-size alignment depends on the SIMD level: native and portable
# objects must not be mixed in one executable.
option(TOUCHLESS_NATIVE "Build everything with -march=native (not portable; for local benchmarking)" OFF)
if(TOUCHLESS_NATIVE)
  target_compile_options(touchless_core INTERFACE -march=native)
endif()

function(touchless_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE touchless::touchless benchmark::benchmark)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0 --benchmark_repetitions=1)
  set_tests_properties(${name}_smoke PROPERTIES LABELS benchmark TIMEOUT 120)
endfunction()

touchless_add_benchmark(bench_msm bench_msm.cpp bench_msm_inline.cpp)
# Templates instantiated (and inlinable) in this file instead of taken from src/msm.cpp.
set_source_files_properties(bench_msm_inline.cpp PROPERTIES COMPILE_DEFINITIONS TOUCHLESS_NO_EXTERN_TEMPLATES)

touchless_add_benchmark(bench_scenario bench_scenario.cpp)
touchless_add_benchmark(bench_tractor bench_tractor.cpp)

# Not a Google Benchmark: a preset runner that prints throughput and the integrator breakdown.
add_executable(touchless_run_preset run_preset.cpp)
target_link_libraries(touchless_run_preset PRIVATE touchless::touchless)
add_test(NAME touchless_run_preset_smoke COMMAND touchless_run_preset fig8 --hours 2 --repeat 1)

# Not a Google Benchmark: the paper presets and the docs/model.md §7 claims, with numbers.
add_executable(touchless_paper_report paper_report.cpp)
target_link_libraries(touchless_paper_report PRIVATE touchless::touchless)
add_test(NAME touchless_paper_report_smoke COMMAND touchless_paper_report --hours 1)

# Not a Google Benchmark: prints the box-and-panel mass properties and the MSM force and
# torque at the paper's 17.5 m separation.
add_executable(touchless_properties properties.cpp)
target_link_libraries(touchless_properties PRIVATE touchless::touchless)
add_test(NAME touchless_properties_smoke COMMAND touchless_properties)
