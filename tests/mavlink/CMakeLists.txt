kestrel_test(NAME mavlink_codec_test SRCS codec_test.cpp parser_test.cpp DEPS kestrel::mavlink)
