facexfer_add_test(transfer_test SOURCES transfer_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
facexfer_add_test(tv_smooth_test SOURCES tv_smooth_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
facexfer_add_test(lid_fit_test SOURCES lid_fit_test.cpp LIBS facexfer_transfer facexfer_eval facexfer_io TIMEOUT 300)
facexfer_add_test(target_shapes_test SOURCES target_shapes_test.cpp LIBS facexfer_transfer TIMEOUT 60)
find_package(TinyGLTF REQUIRED)
facexfer_add_test(transfer_cli_test SOURCES transfer_cli_test.cpp LIBS facexfer_transfer facexfer_mapping facexfer_eval facexfer_io
  TinyGLTF::TinyGLTF TIMEOUT 300)

# Real clients read what `facexfer transfer` writes (the pattern of tests/clients): the fixture
# test builds the mapping of ICT FaceKit onto its own neutral with the mapping stage, transfers
# six shapes and a CSV performance (ARKit-style names) into a GLB with an animation; the Khronos
# validator and three.js's GLTFLoader then read it.
set(ict ${FACEXFER_TEST_DATA_DIR}/ict-facekit)
set(xfer_glb ${CMAKE_CURRENT_BINARY_DIR}/transfer_ict.glb)
set(xfer_shapes jawOpen,eyeBlink_L,eyeBlink_R,mouthSmile_L,mouthSmile_R,browInnerUp_L)
add_test(NAME transfer.cli_make_glb
  COMMAND facexfer transfer --source ${ict} --target ${ict}/generic_neutral_mesh.obj
          --target-landmarks ${ict}/vertex_indices.json --shapes ${xfer_shapes}
          --frames ${CMAKE_CURRENT_SOURCE_DIR}/data/performance.csv
          --report ${CMAKE_CURRENT_BINARY_DIR}/transfer_ict.json -o ${xfer_glb})
set_tests_properties(transfer.cli_make_glb PROPERTIES FIXTURES_SETUP transfer_ict_glb TIMEOUT 300
  ENVIRONMENT "FACEXFER_VALIDATION=1")
find_program(FACEXFER_NODE node)
if(FACEXFER_NODE)
  add_test(NAME transfer.gltf_validator COMMAND ${FACEXFER_NODE} ${CMAKE_SOURCE_DIR}/tests/clients/validate.mjs ${xfer_glb})
  add_test(NAME transfer.three_morph_targets
    COMMAND ${FACEXFER_NODE} ${CMAKE_SOURCE_DIR}/tests/clients/three_load.mjs ${xfer_glb}
            --expect-count 6 --expect-names ${xfer_shapes} --expect-moving)
else()
  foreach(t transfer.gltf_validator transfer.three_morph_targets)
    add_test(NAME ${t} COMMAND ${CMAKE_COMMAND}
      "-DMESSAGE=Node.js (node) was not found when configuring: install Node.js >= 18, then run: npm ci --prefix tests/clients"
      -P ${CMAKE_SOURCE_DIR}/tests/clients/missing_tool.cmake)
  endforeach()
endif()
set_tests_properties(transfer.gltf_validator transfer.three_morph_targets PROPERTIES
  FIXTURES_REQUIRED transfer_ict_glb TIMEOUT 120)
find_package(TinyGLTF REQUIRED)
facexfer_add_test(sequence_test SOURCES sequence_test.cpp LIBS facexfer_transfer facexfer_io TinyGLTF::TinyGLTF
  TIMEOUT 120)
facexfer_add_test(tear_fill_test SOURCES tear_fill_test.cpp LIBS facexfer_transfer facexfer_eval facexfer_io TIMEOUT 300)
facexfer_add_test(mouth_cut_test SOURCES mouth_cut_test.cpp LIBS facexfer_transfer facexfer_eval facexfer_io TIMEOUT 300)
facexfer_add_test(rigid_parts_test SOURCES rigid_parts_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
facexfer_add_test(eye_parts_test SOURCES eye_parts_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
facexfer_add_test(arkit_test SOURCES arkit_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 120)
