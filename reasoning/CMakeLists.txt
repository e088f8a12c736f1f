# reasoning: the general stream-reasoning core — symbols, streams with reorder policies, metric temporal
# logic by progression (execution monitoring, anchoring), the chronicle language and recognition engine.
# No GIS and no traffic here (those are traffic/): the kernel links this for execution monitoring.
# Depends on kestrel::core only (the input-error type of the chronicle loader).
kestrel_module(NAME reasoning
  SRCS
    src/symbols.cpp
    src/mtl.cpp
    src/chronicle_parser.cpp
    src/chronicle_engine.cpp
  DEPS kestrel::core)
