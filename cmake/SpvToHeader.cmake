# Turns a SPIR-V binary into a C++ header with a constexpr uint32_t array.
file(READ ${SPV} hex HEX)
string(LENGTH "${hex}" len)
math(EXPR words "${len} / 8")
# SPIR-V words are little-endian on disk: reverse the four bytes of each word.
string(REGEX REPLACE "(..)(..)(..)(..)" "0x\\4\\3\\2\\1u," body "${hex}")
file(WRITE ${HDR} "// Generated from shaders/${NAME}.comp by cmake/SpvToHeader.cmake. Do not edit.\n#pragma once\n#include <cstdint>\n#include <span>\nnamespace facexfer::spirv {\ninline constexpr uint32_t ${NAME}_words[${words}] = {\n${body}};\ninline constexpr std::span<const uint32_t> ${NAME}{${NAME}_words};\n}  // namespace facexfer::spirv\n")
