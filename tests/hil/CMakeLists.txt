# tests/hil: hardware in the loop in a qemu VM with real kernel drivers (vcan, vivid,
# v4l2loopback). See tests/hil/README.md.
#
# `hil` (label hil) runs on the host: it boots the VM and runs, inside it, every test labelled
# hil_guest (etc/dev/test.sh excludes hil_guest on the host). Register a guest-side test with
# omninav_add_test(<name> LABELS hil_guest ...) or add_test + LABELS hil_guest.
add_test(NAME hil COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-hil.sh ${PROJECT_BINARY_DIR}
  ${PROJECT_SOURCE_DIR})
# The VM emulates two CPUs with the machine's two cores: give it the machine.
set_tests_properties(hil PROPERTIES LABELS hil TIMEOUT 1200 PROCESSORS 2)

add_test(NAME hil_guest_env COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/guest-env-test.sh)
set_tests_properties(hil_guest_env PROPERTIES LABELS hil_guest TIMEOUT 60)

# The CAN command latency on the kernel's vcan (omninav-bench can --bus): the figures are printed
# into the guest log; the test fails if any RPDO went missing or the drives left OPERATION_ENABLED.
add_test(NAME hil_guest_can_latency
  COMMAND $<TARGET_FILE:omninav-bench> can --bus vcan0 --cycles 2000 --seconds 5 --drop 0)
set_tests_properties(hil_guest_can_latency PROPERTIES LABELS hil_guest TIMEOUT 120)
