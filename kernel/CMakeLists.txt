# kernel: periodic executive, control modes, vehicle simulator, mission runner.
kestrel_module(NAME kernel SRCS src/module.cpp DEPS kestrel::hcsm kestrel::gis kestrel::reasoning)
