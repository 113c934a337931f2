# libFuzzer targets (option TOUCHLESS_FUZZ; see tests/fuzz/README section in the top README
# and tests/fuzz/campaign.sh). Each links libFuzzer's main.
foreach(target fuzz_msm fuzz_simulate fuzz_table)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE touchless::touchless)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
