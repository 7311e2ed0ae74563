# andp_check_x86_64_v3(): keeps ANDP_ARCH=x86-64-v3 when the compiler takes -march=x86-64-v3 and the build
# machine runs it (AVX2, FMA, BMI2, ...); otherwise warns and builds for the compiler's default x86-64
# instead (binaries that would stop on an illegal instruction are worse than slower ones, but their numbers
# are not the committed results' bit for bit, and the warning says so). A cross build is not run-checked.
include(CheckCXXCompilerFlag)

function(andp_check_x86_64_v3)
  set(_why "")
  if(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    set(_why "the target processor is ${CMAKE_SYSTEM_PROCESSOR}, not x86-64")
  else()
    check_cxx_compiler_flag(-march=x86-64-v3 ANDP_COMPILER_HAS_X86_64_V3)
    if(NOT ANDP_COMPILER_HAS_X86_64_V3)
      set(_why "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} does not take -march=x86-64-v3")
    elseif(NOT CMAKE_CROSSCOMPILING)
      set(_src "${CMAKE_CURRENT_BINARY_DIR}/andp_cpu_check.cpp")
      file(WRITE "${_src}" [=[
int main() {
  __builtin_cpu_init();
#if defined(__clang__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi2") ? 0 : 1;
#else
  return __builtin_cpu_supports("x86-64-v3") ? 0 : 1;
#endif
}
]=])
      try_run(_run _compiled "${CMAKE_CURRENT_BINARY_DIR}/andp_cpu_check" "${_src}")
      if(NOT _compiled)
        set(_why "the CPU check did not compile")
      elseif(NOT _run EQUAL 0)
        set(_why "this CPU lacks part of x86-64-v3 (AVX2, FMA, BMI2, ...)")
      endif()
    endif()
  endif()
  if(_why)
    message(WARNING "ANDP_ARCH=x86-64-v3 is not possible here (${_why}): building with ANDP_ARCH=generic. "
                    "Trained models and results will differ from the committed ones in the last bits.")
    set(ANDP_ARCH generic PARENT_SCOPE)
  endif()
endfunction()
