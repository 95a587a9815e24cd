# Cross toolchain for armhf Raspberry Pi OS (Debian bookworm or trixie multiarch).
#   cmake -S . -B build-armhf -G Ninja -DCMAKE_TOOLCHAIN_FILE=packaging/cross/arm-linux-gnueabihf.cmake
# Needs crossbuild-essential-armhf and the :armhf -dev packages of the libraries
# (packaging/scripts/install-cross-deps.sh armhf), and qemu-user-static for ctest.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
# GCC notes on 32-bit ARM that passing std::span by value changed in GCC 7.1:
# true and irrelevant, since everything here is built by one GCC 12.
set(CMAKE_CXX_FLAGS_INIT -Wno-psabi)
# Debian's multiarch layout: the target's libraries and CMake packages live in
# /usr/lib/arm-linux-gnueabihf beside the build machine's; this makes find_package and
# find_library look there.
set(CMAKE_LIBRARY_ARCHITECTURE arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# Without this pkg-config answers with the build machine's libraries, and the
# link pulls amd64 objects into an armhf binary.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/arm-linux-gnueabihf/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
# ctest runs the cross-built tests through user-mode QEMU, with the guest's
# root at the host's: its loader and libraries then all come from the
# multiarch libc6:armhf that the :armhf -dev packages pull in. With -L
# /usr/arm-linux-gnueabihf the loader would be the cross toolchain's
# (libc6-armhf-cross, another glibc build) and libc the multiarch one; that
# mix hangs or crashes in the first pthread_create.
# Debian 12's qemu-user-static names it qemu-arm-static; Debian 13's
# qemu-user ships the same static binary as qemu-arm.
find_program(OMEGA_QEMU_USER NAMES qemu-arm-static qemu-arm REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${OMEGA_QEMU_USER};-L;/)
