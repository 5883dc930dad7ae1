# Renderer and automatic-landmark tests (host/render, facexfer landmarks / render). Suites are
# named render* and landmarks*, so `ctest -R "render|landmarks"` selects them.
facexfer_add_test(render_test SOURCES renderer_test.cpp LIBS facexfer_render facexfer_io TIMEOUT 180)
# Runs the facexfer binary (render + dlib + lift), so it needs the CLI built first.
facexfer_add_test(landmarks_test SOURCES landmarks_test.cpp LIBS facexfer_io TIMEOUT 300)
add_dependencies(landmarks_test facexfer)
