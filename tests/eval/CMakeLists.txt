facexfer_add_test(eval_test SOURCES metrics_test.cpp LIBS facexfer_eval)
facexfer_add_test(eval_protocols_test SOURCES protocols_test.cpp LIBS facexfer_eval facexfer_io TIMEOUT 300)
