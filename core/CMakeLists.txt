# core: the few things every module shares and nothing else — the input-error type that names file,
# line, column and what was expected (the CLI has one catch for it), crash-safe output files
# (temporary file + rename; line-buffered logs), and `LAT,LON` text. No third-party dependency.
kestrel_module(NAME core
  SRCS src/input_error.cpp src/atomic_file.cpp src/latlon.cpp)
