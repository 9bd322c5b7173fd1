# hpt::framework: the only library that includes Fast DDS (a PRIVATE dependency). It also
# compiles the generated PubSubTypes and TypeObject code of idl/, so that nothing else needs
# Fast DDS headers beyond the plain types of hpt::msgs.
hpt_add_library(NAME framework
  SOURCES src/participant.cc src/endpoints.cc src/raw.cc src/type_registry.cc src/component.cc
  PUBLIC_DEPS hpt::core hpt::msgs Threads::Threads
  PRIVATE_DEPS fastrtps)
add_library(hpt_msg_support OBJECT ${HPT_MSG_SUPPORT_SOURCES})
add_dependencies(hpt_msg_support hpt_idl_generate)
target_link_libraries(hpt_msg_support PRIVATE hpt::msgs fastrtps)
set_target_properties(hpt_msg_support PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_sources(hpt_framework PRIVATE $<TARGET_OBJECTS:hpt_msg_support>)
