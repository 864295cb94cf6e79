# Warnings for efio's own targets only: never propagated to consumers.
function(efio_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
