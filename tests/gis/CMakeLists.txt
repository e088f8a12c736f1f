kestrel_test(NAME gis_geodesy_test SRCS geodesy_test.cpp DEPS kestrel::gis)
