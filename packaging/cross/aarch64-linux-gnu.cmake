# Cross toolchain for arm64 Raspberry Pi OS (Debian bookworm or trixie multiarch).
#   cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=packaging/cross/aarch64-linux-gnu.cmake
# Needs crossbuild-essential-arm64 and the :arm64 -dev packages of the libraries
# (packaging/scripts/install-cross-deps.sh arm64), and qemu-user-static for ctest.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(OMEGA_TRIPLET aarch64-linux-gnu)
set(OMEGA_DEB_ARCH arm64)
set(OMEGA_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
