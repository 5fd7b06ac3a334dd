# Target: 64-bit Arm Linux boards (Cortex-A53/A55/A72/A76, ARMv8-A, AArch64), Debian's
# aarch64-linux-gnu cross toolchain (package crossbuild-essential-arm64).
# usage: cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=toolchains/aarch64-linux-gnu.cmake \
#              -DROOMSENSE_SYSROOT=/path/to/arm64-sysroot -DCMAKE_BUILD_TYPE=Release
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# A Debian arm64 tree holding the -dev packages .ci/setup lists (toolchains/README.md).
set(ROOMSENSE_SYSROOT "" CACHE PATH "Debian arm64 sysroot with the -dev packages installed")
if(ROOMSENSE_SYSROOT)
  set(CMAKE_SYSROOT ${ROOMSENSE_SYSROOT})
  set(CMAKE_FIND_ROOT_PATH ${ROOMSENSE_SYSROOT})
  set(ENV{PKG_CONFIG_SYSROOT_DIR} ${ROOMSENSE_SYSROOT})
  set(ENV{PKG_CONFIG_LIBDIR} "${ROOMSENSE_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${ROOMSENSE_SYSROOT}/usr/share/pkgconfig")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Tests built for the board run under qemu-user on the build host.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L ${ROOMSENSE_SYSROOT})
