# Cross toolchain for arm64 Raspberry Pi OS (Debian bookworm or trixie multiarch).
#   cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=packaging/cross/aarch64-linux-gnu.cmake
# Needs crossbuild-essential-arm64 and the :arm64 -dev packages of the libraries
# (packaging/scripts/install-cross-deps.sh arm64), and qemu-user-static for ctest.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# Debian's multiarch layout: the target's libraries and CMake packages live in
# /usr/lib/aarch64-linux-gnu beside the build machine's; this makes find_package and
# find_library look there.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# Without this pkg-config answers with the build machine's libraries, and the
# link pulls amd64 objects into an arm64 binary.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
# ctest runs the cross-built tests through user-mode QEMU, with the guest's
# root at the host's: its loader and libraries then all come from the
# multiarch libc6:arm64 that the :arm64 -dev packages pull in. With -L
# /usr/aarch64-linux-gnu the loader would be the cross toolchain's
# (libc6-arm64-cross, another glibc build) and libc the multiarch one; that
# mix hangs or crashes in the first pthread_create.
# Debian 12's qemu-user-static names it qemu-aarch64-static; Debian 13's
# qemu-user ships the same static binary as qemu-aarch64.
find_program(OMEGA_QEMU_USER NAMES qemu-aarch64-static qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${OMEGA_QEMU_USER};-L;/)
