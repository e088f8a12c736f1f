// placeholder translation unit for kestrel::reasoning
namespace kestrel::reasoning { int module_version() { return 0; } }
