# Tests of diffeomap::formats (one line per test executable; shared file).
diffeomap_add_test(test_scenario SOURCES test_scenario.cpp LIBS diffeomap::formats)
diffeomap_add_test(test_dmap SOURCES test_dmap.cpp LIBS diffeomap::formats)
diffeomap_add_test(test_formats SOURCES test_environment.cpp LIBS diffeomap::formats)
diffeomap_add_test(test_geo SOURCES test_geo.cpp LIBS diffeomap::formats PkgConfig::GeographicLib)
