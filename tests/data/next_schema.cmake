# Writes the bundle schema one minor version ahead: the same tables in namespace
# exg.schema_next, Metadata with two more (optional) fields at its end, as a
# later writer would add them. Used by test_bundle_versions.cpp.
#   cmake -DIN=bundle.fbs -DOUT=bundle_next.fbs -P next_schema.cmake
file(READ "${IN}" schema)
string(REPLACE "namespace exg.schema;" "namespace exg.schema_next;" schema "${schema}")
string(REPLACE "  metres_per_unit: float;" "  metres_per_unit: float;\n  next_note: string;\n  next_count: uint64;"
       schema "${schema}")
if(NOT schema MATCHES "next_note" OR NOT schema MATCHES "exg.schema_next")
  message(FATAL_ERROR "next_schema.cmake: ${IN} no longer has the Metadata field this script extends after")
endif()
file(WRITE "${OUT}" "${schema}")
