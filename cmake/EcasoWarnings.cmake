# ecaso_warnings(<target>): the project's warning set on one target. CI (scripts/test, the gcc
# Release build) turns them into errors with -DECASO_WERROR=ON; the default stays OFF so that a
# newer compiler's new warning never breaks a researcher's build.
option(ECASO_WERROR "Treat the warnings of ecaso_warnings() as errors" OFF)

function(ecaso_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wconversion)
  # g++ 12 (Debian 12) at -O3 reports -Wrestrict inside libstdc++ for `"text" + std::string`, a
  # known false positive of that release, and the pattern is everywhere here: off before g++ 13.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(ECASO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
