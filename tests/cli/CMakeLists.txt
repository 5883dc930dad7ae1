# The info and convert commands, run through the built facexfer binary (suites cli*).
facexfer_add_test(cli_io_test SOURCES cli_io_test.cpp LIBS facexfer_io TIMEOUT 120)
add_dependencies(cli_io_test facexfer)  # the tests run the binary: build it first
