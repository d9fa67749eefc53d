# Shared part of the cross toolchain files (toolchain-aarch64.cmake, toolchain-armhf.cmake): Debian's
# cross compiler <triplet>-g++ against a private sysroot made by scripts/fetch-sysroot.sh.
# The including file sets RATTLE_CROSS_TRIPLET, RATTLE_CROSS_PROCESSOR, RATTLE_CROSS_SYSROOT and
# RATTLE_CROSS_QEMU_RUN (the qemu-user wrapper ctest runs the tests through).
# libc, libstdc++ and libgcc come from the cross toolchain (/usr/<triplet>); every other header and
# library is looked up only inside the sysroot. The same file serves the ROS-free cores
# (-DRATTLE_CORES_ONLY=ON) and the catkin build of the nodes: catkin and the message generators are
# architecture-independent, found in the sysroot and run by the host's Python.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR ${RATTLE_CROSS_PROCESSOR})

if(NOT EXISTS "${RATTLE_CROSS_SYSROOT}/usr/lib/${RATTLE_CROSS_TRIPLET}")
  message(FATAL_ERROR "sysroot for ${RATTLE_CROSS_TRIPLET} not found at ${RATTLE_CROSS_SYSROOT}: run "
                      "scripts/fetch-sysroot.sh (or make cores-arm64 / cores-armhf), or pass the sysroot variable")
endif()

find_program(CMAKE_C_COMPILER ${RATTLE_CROSS_TRIPLET}-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER ${RATTLE_CROSS_TRIPLET}-g++ REQUIRED)

# --sysroot: the compiler's <sysroot>/usr/include and <sysroot>/usr/lib/<triplet> replace the
# host's /usr/include and /usr/lib/<triplet>; gcc's own directories keep libc and libstdc++.
set(CMAKE_SYSROOT "${RATTLE_CROSS_SYSROOT}")
# The build tree is a root too (paths inside a root are not moved): catkin finds the package's own
# generated files in its devel space there.
set(CMAKE_FIND_ROOT_PATH "${RATTLE_CROSS_SYSROOT}" "${CMAKE_BINARY_DIR}")
set(CMAKE_LIBRARY_ARCHITECTURE ${RATTLE_CROSS_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)   # build tools (and Python) run on the host
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Shared libraries pull others (liblapack.so.3 from Simbody, libgfortran.so.5 from MUMPS, libz.so.1
# from /lib/<triplet>...): let the linker resolve them in the sysroot. BLAS/LAPACK sit in Debian's
# alternatives directories.
set(_rattle_libdir "${RATTLE_CROSS_SYSROOT}/usr/lib/${RATTLE_CROSS_TRIPLET}")
set(_rattle_rpath_link "-Wl,-rpath-link,${_rattle_libdir}:${_rattle_libdir}/blas:${_rattle_libdir}/lapack:${RATTLE_CROSS_SYSROOT}/lib/${RATTLE_CROSS_TRIPLET}:${RATTLE_CROSS_SYSROOT}/usr/lib")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_rattle_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_rattle_rpath_link}")

# pkg-config (Ipopt): only the sysroot's .pc files, with their -I/-L paths moved into the sysroot.
# ipopt.pc carries -DHAVE_CSTDDEF in its Cflags, which the cores' Ipopt headers need.
set(ENV{PKG_CONFIG_DIR} "")
set(ENV{PKG_CONFIG_LIBDIR}
    "${_rattle_libdir}/pkgconfig:${RATTLE_CROSS_SYSROOT}/usr/lib/pkgconfig:${RATTLE_CROSS_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${RATTLE_CROSS_SYSROOT}")
set(ENV{PKG_CONFIG_PATH} "")

# ctest runs the tests under qemu-user (libraries from the sysroot, loader and libc from the cross
# toolchain); make test-cores-<arch> uses the same wrapper.
set(CMAKE_CROSSCOMPILING_EMULATOR "${RATTLE_CROSS_QEMU_RUN};--sysroot=${RATTLE_CROSS_SYSROOT}")

# catkin asserts that it finds librt, which lives with libc in the cross toolchain, not in the
# sysroot (since glibc 2.34 an empty stub: the static one adds nothing to the link).
if(EXISTS "/usr/${RATTLE_CROSS_TRIPLET}/lib/librt.a")
  set(RT_LIBRARY "/usr/${RATTLE_CROSS_TRIPLET}/lib/librt.a" CACHE FILEPATH "librt of the cross toolchain")
endif()
