# hpt::framework: the only library that includes Fast DDS (a PRIVATE dependency). It also links
# the generated PubSubTypes (idl/, hpt_msg_support), so that nothing else needs Fast DDS headers
# beyond the plain types of hpt::msgs.
hpt_add_library(NAME framework
  SOURCES src/participant.cc src/participant_options.cc src/endpoints.cc src/raw.cc src/type_registry.cc src/component.cc
          src/msg_conversions.cc src/security.cc src/clock_sync.cc src/domain_lease.cc
  PUBLIC_DEPS hpt::core hpt::msgs Threads::Threads
  PRIVATE_DEPS fastrtps OpenSSL::Crypto)
target_sources(hpt_framework PRIVATE $<TARGET_OBJECTS:hpt_msg_support>)
# Fast DDS's headers declare global comparison templates for ReturnCode_t that make Eigen's own
# enum comparisons ambiguous: the one source that works on Eigen types compiles on its own.
set_source_files_properties(src/msg_conversions.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
