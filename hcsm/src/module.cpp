// placeholder translation unit for kestrel::hcsm
namespace kestrel::hcsm { int module_version() { return 0; } }
