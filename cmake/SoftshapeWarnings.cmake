# softshape_target_warnings(<target>): the project's warning set, applied only to our own targets.
function(softshape_target_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wold-style-cast
    -Wnon-virtual-dtor -Woverloaded-virtual -Wimplicit-fallthrough -Wvla -Wformat=2
    -Wnull-dereference -Wdouble-promotion)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 reports false -Wrestrict/-Wstringop-overflow positives inside std::string at -O3
    # (GCC bugs 105329, 105651); they are not errors in our code.
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-stringop-overflow)
    # At -O3 (release) GCC 12 also reports false -Wnull-dereference positives inside Eigen's
    # dynamic-size operator[] (e.g. `q[2] *= 0.01` on a VectorXd); dev and asan builds keep it.
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-Wno-null-dereference>)
    if(SOFTSHAPE_NATIVE)
      # With AVX-512, GCC 12 reports false -Wuninitialized/-Wmaybe-uninitialized inside its own
      # avx512fintrin.h (`__m512d __Y = __Y;`, the _mm512_undefined_pd idiom, GCC bug 105593)
      # wherever Eigen's AVX-512 kernels are inlined into our code. The portable asan build,
      # which CI runs too, keeps both warnings as errors.
      target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
  endif()
  if(SOFTSHAPE_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
