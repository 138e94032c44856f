# Turns a SPIR-V binary into a C++ header: static const uint32_t NAME[] = {...};
# Usage: cmake -DINPUT=x.spv -DOUTPUT=x.spv.h -DNAME=kXSpv -P embed_spirv.cmake
file(READ "${INPUT}" hex HEX)
string(LENGTH "${hex}" len)
set(words "")
set(i 0)
while(i LESS len)
  string(SUBSTRING "${hex}" ${i} 8 w)
  # little-endian bytes -> one 32-bit word
  string(SUBSTRING "${w}" 0 2 b0)
  string(SUBSTRING "${w}" 2 2 b1)
  string(SUBSTRING "${w}" 4 2 b2)
  string(SUBSTRING "${w}" 6 2 b3)
  string(APPEND words "0x${b3}${b2}${b1}${b0},")
  math(EXPR i "${i} + 8")
endwhile()
file(WRITE "${OUTPUT}" "// Generated from ${INPUT}; do not edit.\n#pragma once\n#include <cstdint>\nalignas(4) static const uint32_t ${NAME}[] = {${words}};\n")
