# One INTERFACE target carries the project's warnings and optional sanitizers.
add_library(kickgas_warnings INTERFACE)
target_compile_options(kickgas_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(KICKGAS_NATIVE)
  target_compile_options(kickgas_warnings INTERFACE -march=native)
endif()
if(KICKGAS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
