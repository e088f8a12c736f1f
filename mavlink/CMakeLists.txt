# mavlink: MAVLink v2 (and reading v1) — message definitions generated from mavlink-mappings
# (tools/gen_messages.js), X.25 CRC with CRC_EXTRA, signing (SHA-256 from OpenSSL's libcrypto), the
# v2 encoder and a streaming parser that drops and counts bad frames. No I/O: the kernel puts it on
# UDP (the `sim serve --mavlink` server and the MAVLink vehicle backend). docs/MAVLINK.md.
kestrel_module(NAME mavlink
  SRCS src/messages.cpp src/frame.cpp src/parser.cpp src/signing.cpp
  DEPS kestrel::core
  PRIVATE_DEPS OpenSSL::Crypto)
