# gis: geodesy (GeographicLib), road network store (SQLite), spatial index, map matching, elevation.
# Depends on no other Kestrel module.
kestrel_module(NAME gis
  SRCS src/geodesy.cpp
  DEPS
  PRIVATE_DEPS ${GeographicLib_LIBRARIES})
