# Target: 32-bit Arm Linux boards with hardware float (ARMv7-A, e.g. Cortex-A7/A9/A17 with NEON),
# Debian's arm-linux-gnueabihf cross toolchain (package crossbuild-essential-armhf).
# This is armhf (32-bit). For 64-bit boards use aarch64-linux-gnu.cmake.
# usage: cmake -S . -B build-armhf -DCMAKE_TOOLCHAIN_FILE=toolchains/armhf-linux-gnueabihf.cmake \
#              -DROOMSENSE_SYSROOT=/path/to/armhf-sysroot -DCMAKE_BUILD_TYPE=Release
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)

set(ROOMSENSE_SYSROOT "" CACHE PATH "Debian armhf sysroot with the -dev packages installed")
if(ROOMSENSE_SYSROOT)
  set(CMAKE_SYSROOT ${ROOMSENSE_SYSROOT})
  set(CMAKE_FIND_ROOT_PATH ${ROOMSENSE_SYSROOT})
  set(ENV{PKG_CONFIG_SYSROOT_DIR} ${ROOMSENSE_SYSROOT})
  set(ENV{PKG_CONFIG_LIBDIR} "${ROOMSENSE_SYSROOT}/usr/lib/arm-linux-gnueabihf/pkgconfig:${ROOMSENSE_SYSROOT}/usr/share/pkgconfig")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm -L ${ROOMSENSE_SYSROOT})
