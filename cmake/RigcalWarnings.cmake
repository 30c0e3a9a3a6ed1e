# rigcal_target_defaults(target): warnings (and -Werror in CI) on rigcal's own code only;
# third-party headers come in as SYSTEM includes through their imported targets.
function(rigcal_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(RIGCAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(RIGCAL_SANITIZE)
  # Eigen stops trusting malloc's alignment under ASan and switches to its own aligned allocator;
  # Debian's libceres.a, built without ASan, inlines the plain one. Mixed, one side frees what the
  # other allocated. glibc's malloc is 16-byte aligned on x86-64, which is all Eigen asks for here.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(RIGCAL_TSAN)
  if(RIGCAL_SANITIZE)
    message(FATAL_ERROR "RIGCAL_TSAN and RIGCAL_SANITIZE cannot be combined (ThreadSanitizer excludes ASan)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
