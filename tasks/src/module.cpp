// placeholder translation unit for kestrel::tasks
namespace kestrel::tasks { int module_version() { return 0; } }
