# facexfer_embed_shaders(target shader.comp ...)
# Compiles each GLSL compute shader with glslangValidator at build time into SPIR-V, embeds it as
# a uint32_t array in a generated header `shaders/<name>.spv.h` (namespace facexfer::spirv,
# array `<name>`), and keeps the readable disassembly `<name>.spvasm` in the build folder.
# No SPIR-V is committed and nothing is compiled at run time.
function(facexfer_embed_shaders target)
  set(out_dir ${CMAKE_BINARY_DIR}/generated/shaders)
  file(MAKE_DIRECTORY ${out_dir})
  set(headers)
  foreach(src ${ARGN})
    get_filename_component(name ${src} NAME_WE)
    set(spv ${out_dir}/${name}.spv)
    set(hdr ${out_dir}/${name}.spv.h)
    set(asm ${out_dir}/${name}.spvasm)
    set(disasm_cmd)
    if(SPIRV_DIS)
      set(disasm_cmd COMMAND ${SPIRV_DIS} ${spv} -o ${asm})
    endif()
    add_custom_command(
      OUTPUT ${hdr}
      COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.1 -I${CMAKE_SOURCE_DIR}/shaders
              -o ${spv} ${src}
      ${disasm_cmd}
      COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -DHDR=${hdr} -DNAME=${name}
              -P ${CMAKE_SOURCE_DIR}/cmake/SpvToHeader.cmake
      DEPENDS ${src} ${CMAKE_SOURCE_DIR}/cmake/SpvToHeader.cmake
      IMPLICIT_DEPENDS CXX ${src}
      COMMENT "glslang: ${name}.comp -> embedded SPIR-V"
      VERBATIM)
    list(APPEND headers ${hdr})
  endforeach()
  file(GLOB shader_includes CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.glsl)
  add_custom_target(${target}_gen DEPENDS ${headers})
  add_library(${target} INTERFACE)
  add_dependencies(${target} ${target}_gen)
  target_include_directories(${target} INTERFACE ${CMAKE_BINARY_DIR}/generated)
endfunction()
