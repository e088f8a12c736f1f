# hcsm: placeholder until its issue lands.
kestrel_module(NAME hcsm SRCS src/module.cpp)
