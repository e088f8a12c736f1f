# reasoning: placeholder until its issue lands.
kestrel_module(NAME reasoning SRCS src/module.cpp DEPS kestrel::gis)
