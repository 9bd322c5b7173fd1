# Script mode (cmake -P): writes OUTPUT, a C++ source holding the text of every IDL file in FILES
# (a ;-list of paths), so that the recorder can store each type's schema in its recordings.
set(text "// Generated from idl/*.idl by components/recorder/cmake/embed_idl.cmake; do not edit.\n")
string(APPEND text "#include \"idl_sources.h\"\n\nnamespace hpt::recorder::internal {\n\n")
string(APPEND text "const std::vector<IdlSource>& EmbeddedIdlSources() {\n  static const std::vector<IdlSource> k = {\n")
foreach(f IN LISTS FILES)
  get_filename_component(name "${f}" NAME)
  file(READ "${f}" body)
  string(APPEND text "    {\"${name}\", R\"hptidl(${body})hptidl\"},\n")
endforeach()
string(APPEND text "  };\n  return k;\n}\n\n}  // namespace hpt::recorder::internal\n")
file(WRITE "${OUTPUT}.tmp" "${text}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
