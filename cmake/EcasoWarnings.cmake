# ecaso_warnings(<target>): the project's warning set on one target. CI (scripts/test, the gcc
# Release build) turns them into errors with -DECASO_WERROR=ON; the default stays OFF so that a
# newer compiler's new warning never breaks a researcher's build.
option(ECASO_WERROR "Treat the warnings of ecaso_warnings() as errors" OFF)

function(ecaso_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wconversion)
  if(ECASO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
