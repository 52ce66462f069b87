# qos/: XML QoS profiles (profiles/speleo_qos.xml) and the typed C++ side Fast DDS 2.9 cannot take from XML:
# transports, discovery lease, flow controllers (link budgets); counting listeners; the owned participant.
file(GLOB qos_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_qos STATIC ${qos_srcs})
target_include_directories(speleo_qos PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_qos PUBLIC fastrtps fastcdr speleo::idl PRIVATE speleo_warnings)
target_compile_definitions(speleo_qos PRIVATE
  SPELEO_QOS_PROFILES_FILE="${CMAKE_CURRENT_SOURCE_DIR}/profiles/speleo_qos.xml")
set_target_properties(speleo_qos PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(speleo::qos ALIAS speleo_qos)
