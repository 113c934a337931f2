# libFuzzer targets (option TOUCHLESS_FUZZ; see docs/engine.md §4, "Fuzzing and sanitizers",
# and tests/fuzz/campaign.sh). Each links libFuzzer's main.
foreach(target fuzz_msm fuzz_simulate fuzz_tractor fuzz_table)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE touchless::touchless)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
