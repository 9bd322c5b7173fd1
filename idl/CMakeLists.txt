# The wire types. fastddsgen 2.3.0 runs at build time (-typeobject, case-sensitive identifiers)
# and writes its code into the build tree under gen/hpt/msg/; nothing generated is committed.
#   hpt::msgs         the plain C++ types and their TypeObjects: what components and tests use.
#                     The generated constructors register the TypeObjects, so that code lives
#                     here, linked PRIVATE to Fast DDS's library; no header of Fast DDS beyond
#                     its header-only fixed-size strings reaches a user of hpt::msgs.
#   hpt_msg_support   the PubSubTypes (the DDS TopicDataTypes), an object library linked into
#                     hpt::framework alone, so that Fast DDS stays a private dependency of it.

set(HPT_IDL_FILES common vision robot teach sim system settings)
set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen/hpt/msg")
file(MAKE_DIRECTORY "${gen_dir}")

set(type_sources "")
set(support_sources "")
set(idl_paths "")
foreach(idl IN LISTS HPT_IDL_FILES)
  list(APPEND idl_paths "${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl")
  list(APPEND type_sources "${gen_dir}/${idl}.cxx" "${gen_dir}/${idl}TypeObject.cxx")
  list(APPEND support_sources "${gen_dir}/${idl}PubSubTypes.cxx")
endforeach()

set(all_outputs ${type_sources} ${support_sources})
foreach(idl IN LISTS HPT_IDL_FILES)
  list(APPEND all_outputs "${gen_dir}/${idl}.h" "${gen_dir}/${idl}PubSubTypes.h" "${gen_dir}/${idl}TypeObject.h")
endforeach()

add_custom_command(
  OUTPUT ${all_outputs}
  COMMAND "${HPT_FASTDDSGEN}" -cs -typeobject -replace -I "${CMAKE_CURRENT_SOURCE_DIR}" -d "${gen_dir}" ${idl_paths}
          > "${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log"
  DEPENDS ${idl_paths}
  COMMENT "fastddsgen: generating the HumanPT wire types"
  VERBATIM)
add_custom_target(hpt_idl_generate DEPENDS ${all_outputs})

add_library(hpt_msgs STATIC ${type_sources})
add_library(hpt::msgs ALIAS hpt_msgs)
add_dependencies(hpt_msgs hpt_idl_generate)
target_include_directories(hpt_msgs PUBLIC "${CMAKE_CURRENT_BINARY_DIR}/gen"
  "$<TARGET_PROPERTY:fastrtps,INTERFACE_INCLUDE_DIRECTORIES>")
target_compile_features(hpt_msgs PUBLIC cxx_std_20)
set_target_properties(hpt_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hpt_msgs PUBLIC fastcdr PRIVATE fastrtps)

# The PubSubTypes, compiled here (beside the command that generates them, so that only one rule
# ever runs fastddsgen) and linked into hpt::framework alone.
add_library(hpt_msg_support OBJECT ${support_sources})
add_dependencies(hpt_msg_support hpt_idl_generate)
target_link_libraries(hpt_msg_support PRIVATE hpt_msgs fastrtps)
set_target_properties(hpt_msg_support PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(HPT_IDL_DIR "${CMAKE_CURRENT_SOURCE_DIR}" PARENT_SCOPE)
