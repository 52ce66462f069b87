# deploy/netns/: the multi-host harness on one machine (speleo-netns.sh: one network namespace per host, tc
# tbf shaping) and speleo-link-forwarder (loss and delay in user space: this kernel has no netem).
find_package(CLI11 REQUIRED)
add_executable(speleo-link-forwarder link_forwarder.cpp)
target_link_libraries(speleo-link-forwarder PRIVATE CLI11::CLI11 speleo_warnings)
