# hcsm fuzzers (clang, -DKESTREL_BUILD_FUZZ=ON). Seed corpora in corpus/; a short run is part of CI
# (see docs/HCSM.md "Fuzzing"), long runs are documented there.
kestrel_fuzzer(NAME hcsm_loader_fuzzer SRCS loader_fuzzer.cpp DEPS kestrel::hcsm)
kestrel_fuzzer(NAME hcsm_expression_fuzzer SRCS expression_fuzzer.cpp DEPS kestrel::hcsm)
