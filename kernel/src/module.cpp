// placeholder translation unit for kestrel::kernel
namespace kestrel::kernel { int module_version() { return 0; } }
