# CMake toolchain file: cross-build for 32-bit ARM hard-float Linux (armhf, Astrobee's own
# architecture) with Debian's cross compiler (g++-arm-linux-gnueabihf) against the private sysroot
# made by scripts/fetch-sysroot.sh armhf. Used by `make cores-armhf`.
set(RATTLE_CROSS_TRIPLET arm-linux-gnueabihf)
set(RATTLE_CROSS_PROCESSOR arm)
if(NOT RATTLE_ARMHF_SYSROOT)
  if(DEFINED ENV{RATTLE_ARMHF_SYSROOT})
    set(RATTLE_ARMHF_SYSROOT "$ENV{RATTLE_ARMHF_SYSROOT}")
  else()
    get_filename_component(RATTLE_ARMHF_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../.ws/sysroot-armhf" ABSOLUTE)
  endif()
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES RATTLE_ARMHF_SYSROOT)
set(RATTLE_CROSS_SYSROOT "${RATTLE_ARMHF_SYSROOT}")
get_filename_component(RATTLE_CROSS_QEMU_RUN "${CMAKE_CURRENT_LIST_DIR}/../scripts/qemu-armhf-run.sh" ABSOLUTE)
include("${CMAKE_CURRENT_LIST_DIR}/toolchain-debian-cross.cmake")
