# Cross toolchain for armhf Raspberry Pi OS (Debian bookworm or trixie multiarch).
#   cmake -S . -B build-armhf -G Ninja -DCMAKE_TOOLCHAIN_FILE=packaging/cross/arm-linux-gnueabihf.cmake
# Needs crossbuild-essential-armhf and the :armhf -dev packages of the libraries
# (packaging/scripts/install-cross-deps.sh armhf), and qemu-user-static for ctest.
set(CMAKE_SYSTEM_PROCESSOR arm)
set(OMEGA_TRIPLET arm-linux-gnueabihf)
set(OMEGA_DEB_ARCH armhf)
set(OMEGA_QEMU qemu-arm)
# GCC notes on 32-bit ARM that passing std::span by value changed in GCC 7.1:
# true and irrelevant, since everything here is built by one GCC 12.
set(CMAKE_CXX_FLAGS_INIT -Wno-psabi)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
