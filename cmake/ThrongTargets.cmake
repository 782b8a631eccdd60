# Per-target settings: warnings, sanitizers, and the floating-point rules the deterministic
# simulation depends on. No global add_definitions; every target opts in.

function(throng_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor)
  if(THRONG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(THRONG_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(THRONG_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# Simulation code: same inputs, same bits. No fast-math, no fused multiply-add contraction
# (FMA on one machine and not another, or in a vector loop and not its scalar tail, would
# change results). -fno-math-errno and -fno-trapping-math change no result: they let GCC
# vectorise sqrt and speculate float->int conversions in the neighbour loop.
function(throng_deterministic_fp target)
  target_compile_options(${target} PRIVATE -ffp-contract=off -fno-fast-math -fno-math-errno
                                   -fno-trapping-math)
endfunction()
