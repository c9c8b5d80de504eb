# Tests of common/: the strict JSON reader's limits (nesting depth, bounded error dumps).
roverlab_add_test(common_test SOURCES json_fields_test.cpp LIBS roverlab_common)
