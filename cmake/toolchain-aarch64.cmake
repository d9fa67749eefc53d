# CMake toolchain file: cross-build the ROS-free cores for aarch64 (arm64) Linux with Debian's
# cross compiler (g++-aarch64-linux-gnu) against the private sysroot made by
# scripts/fetch-arm64-sysroot.sh. Used by `make cores-arm64`; by hand:
#   cmake -S . -B .ws/cores-arm64 -DRATTLE_CORES_ONLY=ON \
#         -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64.cmake [-DRATTLE_ARM64_SYSROOT=<dir>]
# libc, libstdc++ and libgcc come from the cross toolchain (/usr/aarch64-linux-gnu); every other
# header and library is looked up only inside the sysroot.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(RATTLE_ARM64_TRIPLET aarch64-linux-gnu)

if(NOT RATTLE_ARM64_SYSROOT)
  if(DEFINED ENV{RATTLE_ARM64_SYSROOT})
    set(RATTLE_ARM64_SYSROOT "$ENV{RATTLE_ARM64_SYSROOT}")
  else()
    get_filename_component(RATTLE_ARM64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../.ws/sysroot-arm64" ABSOLUTE)
  endif()
endif()
if(NOT EXISTS "${RATTLE_ARM64_SYSROOT}/usr/lib/${RATTLE_ARM64_TRIPLET}")
  message(FATAL_ERROR "arm64 sysroot not found at ${RATTLE_ARM64_SYSROOT}: run scripts/fetch-arm64-sysroot.sh "
                      "(or make cores-arm64), or pass -DRATTLE_ARM64_SYSROOT=<dir>")
endif()
# try_compile projects re-read this file: hand them the sysroot location.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES RATTLE_ARM64_SYSROOT)

find_program(CMAKE_C_COMPILER ${RATTLE_ARM64_TRIPLET}-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER ${RATTLE_ARM64_TRIPLET}-g++ REQUIRED)

# --sysroot: the compiler's <sysroot>/usr/include and <sysroot>/usr/lib/<triplet> replace the
# host's /usr/include and /usr/lib/<triplet>; gcc's own directories keep libc and libstdc++.
set(CMAKE_SYSROOT "${RATTLE_ARM64_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${RATTLE_ARM64_SYSROOT}")
set(CMAKE_LIBRARY_ARCHITECTURE ${RATTLE_ARM64_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)   # build tools run on the host
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Shared libraries pull others (liblapack.so.3 from Simbody, libgfortran.so.5 from MUMPS...): let
# the linker resolve them in the sysroot. BLAS/LAPACK sit in Debian's alternatives directories.
set(_rattle_libdir "${RATTLE_ARM64_SYSROOT}/usr/lib/${RATTLE_ARM64_TRIPLET}")
set(_rattle_rpath_link "-Wl,-rpath-link,${_rattle_libdir}:${_rattle_libdir}/blas:${_rattle_libdir}/lapack:${RATTLE_ARM64_SYSROOT}/usr/lib")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_rattle_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_rattle_rpath_link}")

# pkg-config (Ipopt): only the sysroot's .pc files, with their -I/-L paths moved into the sysroot.
# ipopt.pc carries -DHAVE_CSTDDEF in its Cflags, which the cores' Ipopt headers need.
set(ENV{PKG_CONFIG_DIR} "")
set(ENV{PKG_CONFIG_LIBDIR}
    "${RATTLE_ARM64_SYSROOT}/usr/lib/${RATTLE_ARM64_TRIPLET}/pkgconfig:${RATTLE_ARM64_SYSROOT}/usr/lib/pkgconfig:${RATTLE_ARM64_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${RATTLE_ARM64_SYSROOT}")
set(ENV{PKG_CONFIG_PATH} "")

# ctest runs the tests under qemu-user through scripts/qemu-aarch64-run.sh (libraries from the
# sysroot, loader and libc from the cross toolchain); make test-cores-arm64 uses the same wrapper.
get_filename_component(_rattle_qemu_run "${CMAKE_CURRENT_LIST_DIR}/../scripts/qemu-aarch64-run.sh" ABSOLUTE)
set(CMAKE_CROSSCOMPILING_EMULATOR "${_rattle_qemu_run};--sysroot=${RATTLE_ARM64_SYSROOT}")
