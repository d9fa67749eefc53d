# Opt-in vector instructions for a build that runs where it is built (not a cross-build):
# -DRATTLE_HOST_SIMD=ON adds -march=x86-64-v3 (AVX2 and FMA, every x86-64 since about 2013-2015) when
# the compiler accepts it and this machine runs it. Eigen's dense kernels then use 4-wide FMA
# packets instead of SSE2's 2-wide ones: the local planner's iterations take about 20 % less time
# (factorisation 37 % less; rattle_local_planner/README.md). Off by default, as Eigen's ABI changes
# with it: fixed-size types such as Vector4d align to 32 bytes instead of 16, so C++ code that links
# the rattle libraries and shares Eigen objects with them must be built with the same flag.
#
# Eigen's heap allocator then aligns to 32 bytes (its own scheme on top of malloc) where Debian's
# baseline-built libraries that instantiate Eigen (libompl) use plain malloc. Each shared object must
# therefore use its own instantiations: -fvisibility-inlines-hidden keeps ours (Eigen's are inline)
# out of the dynamic symbol tables, so that neither side's calls bind to the other's copy. (Measured:
# a library built with these flags, loaded by a test program built without them, had its Eigen
# resize() bound to the program's plain malloc and its inlined free() read 8 bytes before the block;
# it crashed in StageKkt::factor.) No Eigen object changes hands with libompl (the projection is
# written through an Eigen::Ref into OMPL's own vector).
option(RATTLE_HOST_SIMD "Build with AVX2/FMA (x86-64-v3) when this machine runs it" OFF)
set(RATTLE_SIMD_LEVEL "baseline")
if(RATTLE_HOST_SIMD AND NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs("
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1;
    }" RATTLE_HOST_RUNS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  if(RATTLE_HOST_RUNS_X86_64_V3)
    add_compile_options(-march=x86-64-v3 -fvisibility-inlines-hidden)
    set(RATTLE_SIMD_LEVEL "x86-64-v3")
  endif()
endif()
message(STATUS "rattle: vector instructions ${RATTLE_SIMD_LEVEL}")
