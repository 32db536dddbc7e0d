# model.h's numeric constants for the shaders (run with cmake -P): every
# `#define TYN_NAME value` of -DHEADER whose value is a number or an expression of
# numbers and other TYN_ names becomes the same #define in -DOUT, so that model.glsl
# cannot drift from the C model.
file(STRINGS "${HEADER}" lines REGEX "^#define TYN_[A-Z0-9_]+ ")
set(content "// generated from include/tyndall/model.h by cmake/glsl_defines.cmake: do not edit\n")
foreach(line IN LISTS lines)
  string(REGEX REPLACE "[ \t]*/\\*.*$" "" line "${line}")
  if(line MATCHES "^#define (TYN_[A-Z0-9_]+) +([-+()0-9.eE fA-Z_]+)$")
    set(name "${CMAKE_MATCH_1}")
    set(value "${CMAKE_MATCH_2}")
    string(REGEX REPLACE "([0-9.])f$" "\\1" value "${value}")
    string(APPEND content "#define ${name} ${value}\n")
  endif()
endforeach()
file(WRITE "${OUT}.tmp" "${content}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
