# Warnings are errors for the project's own targets; imported targets are
# included as SYSTEM so their headers do not trip them.
add_library(omega_warnings INTERFACE)
target_compile_options(omega_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror -Wshadow
                                                -Wnon-virtual-dtor -Wold-style-cast)
