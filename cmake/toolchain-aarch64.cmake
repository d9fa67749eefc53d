# CMake toolchain file: cross-build for aarch64 (arm64) Linux with Debian's cross compiler
# (g++-aarch64-linux-gnu) against the private sysroot made by scripts/fetch-sysroot.sh arm64.
# Used by `make cores-arm64` (ROS-free cores, their gtests and benchmarks) and `make nodes-arm64`
# (the catkin package with the nodes). By hand:
#   cmake -S . -B .ws/cores-arm64 -DRATTLE_CORES_ONLY=ON \
#         -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64.cmake [-DRATTLE_ARM64_SYSROOT=<dir>]
set(RATTLE_CROSS_TRIPLET aarch64-linux-gnu)
set(RATTLE_CROSS_PROCESSOR aarch64)
if(NOT RATTLE_ARM64_SYSROOT)
  if(DEFINED ENV{RATTLE_ARM64_SYSROOT})
    set(RATTLE_ARM64_SYSROOT "$ENV{RATTLE_ARM64_SYSROOT}")
  else()
    get_filename_component(RATTLE_ARM64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../.ws/sysroot-arm64" ABSOLUTE)
  endif()
endif()
# try_compile projects re-read this file: hand them the sysroot location.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES RATTLE_ARM64_SYSROOT)
set(RATTLE_CROSS_SYSROOT "${RATTLE_ARM64_SYSROOT}")
get_filename_component(RATTLE_CROSS_QEMU_RUN "${CMAKE_CURRENT_LIST_DIR}/../scripts/qemu-aarch64-run.sh" ABSOLUTE)
include("${CMAKE_CURRENT_LIST_DIR}/toolchain-debian-cross.cmake")
