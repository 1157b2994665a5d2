# PCL_SPNERF_BUILD_FUZZERS=ON: every target of this configuration (the library first of all) is
# compiled with libFuzzer's coverage instrumentation plus ASan and UBSan; the fuzz_<name>
# executables of fuzz/ link the libFuzzer driver. Use `cmake --preset fuzz` or fuzz/run_all.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PCL_SPNERF_BUILD_FUZZERS needs clang with libFuzzer (Debian: clang-14 libclang-rt-14-dev); "
                      "configure a separate build folder with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang "
                      "or use `cmake --preset fuzz`")
endif()
set(PCL_SPNERF_FUZZ_SANITIZERS "address,undefined")
add_compile_options(-fsanitize=fuzzer-no-link,${PCL_SPNERF_FUZZ_SANITIZERS} -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined -gline-tables-only)
# Defined for code that wants to skip work that only costs fuzzing time (none at present).
add_compile_definitions(PCL_SPNERF_FUZZING_BUILD=1)
add_link_options(-fsanitize=${PCL_SPNERF_FUZZ_SANITIZERS})
