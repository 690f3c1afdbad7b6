# One place for the language, warning and sanitizer policy of every terracast target.

# TERRACAST_SANITIZE: empty (off), "address" (ASan + UBSan) or "thread" (TSan).
# scripts/sanitize configures build-asan / build-tsan with it.
set(TERRACAST_SANITIZE "" CACHE STRING "Sanitizer for every terracast target: empty, address or thread")
set_property(CACHE TERRACAST_SANITIZE PROPERTY STRINGS "" address thread)
if(TERRACAST_SANITIZE STREQUAL "address")
  set(_terracast_sanitize_flags
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
elseif(TERRACAST_SANITIZE STREQUAL "thread")
  set(_terracast_sanitize_flags -fsanitize=thread -fno-omit-frame-pointer)
elseif(NOT TERRACAST_SANITIZE STREQUAL "")
  message(FATAL_ERROR "TERRACAST_SANITIZE must be empty, address or thread (got '${TERRACAST_SANITIZE}')")
else()
  set(_terracast_sanitize_flags)
endif()
# TERRACAST_FUZZ (clang): every target gets libFuzzer's coverage instrumentation;
# the fuzz/ targets add libFuzzer's main. scripts/fuzz configures build-fuzz with it.
if(TERRACAST_FUZZ)
  list(APPEND _terracast_sanitize_flags -fsanitize=fuzzer-no-link)
endif()

function(terracast_configure_target target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wshadow -Wconversion  # not -Wsign-conversion: size_t(i) casts everywhere
    $<$<BOOL:${TERRACAST_WERROR}>:-Werror>
    ${_terracast_sanitize_flags})
  target_link_options(${target} PRIVATE ${_terracast_sanitize_flags})
  target_compile_definitions(${target} PUBLIC GLM_FORCE_EXPLICIT_CTOR GLM_FORCE_XYZW_ONLY)
endfunction()
