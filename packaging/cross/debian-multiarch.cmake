# What the cross toolchain files share: a Debian multiarch target, found by
# CMake and pkg-config in the target's own library directory, its tests run
# under user-mode QEMU. The including file sets OMEGA_TRIPLET (the GNU triplet,
# arm-linux-gnueabihf), OMEGA_DEB_ARCH (Debian's name, armhf) and OMEGA_QEMU
# (the emulator's name, qemu-arm) first.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${OMEGA_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${OMEGA_TRIPLET}-g++)
# Debian's multiarch layout: the target's libraries and CMake packages live in
# /usr/lib/<triplet> beside the build machine's; this makes find_package and
# find_library look there.
set(CMAKE_LIBRARY_ARCHITECTURE ${OMEGA_TRIPLET})
set(CMAKE_FIND_ROOT_PATH /usr/${OMEGA_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# Without this pkg-config answers with the build machine's libraries, and the
# link pulls amd64 objects into a ${OMEGA_DEB_ARCH} binary.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${OMEGA_TRIPLET}/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
# ctest runs the cross-built tests through user-mode QEMU, with the guest's
# root at the host's: its loader and libraries then all come from the
# multiarch libc6:<arch> that the :<arch> -dev packages pull in. With -L
# /usr/<triplet> the loader would be the cross toolchain's (libc6-<arch>-cross,
# another glibc build) and libc the multiarch one; that mix hangs or crashes
# in the first pthread_create. Debian 12's qemu-user-static names the emulator
# qemu-<cpu>-static; Debian 13's qemu-user ships the same static binary as
# qemu-<cpu>.
find_program(OMEGA_QEMU_USER NAMES ${OMEGA_QEMU}-static ${OMEGA_QEMU} REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${OMEGA_QEMU_USER};-L;/)
