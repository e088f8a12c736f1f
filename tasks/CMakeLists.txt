# tasks: task procedures — area coverage planning and push-button missions.
kestrel_module(NAME tasks SRCS src/module.cpp DEPS kestrel::kernel kestrel::gis kestrel::reasoning)
