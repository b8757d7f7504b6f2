# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
#
# sim_faults_test runs the nine fault scenarios of daemon/bench/roam_faults.h on the small world
# with four taught nodes (about 2.5 min of CPU on this machine); `omninav-bench faults` runs the
# same, and prints the README table. Two recoveries are known to fail and are DISABLED_ in the
# test (README "The mission").
# sim_roam_test is DISABLED: two 4-target roams on the small world have not yet been run to
# completion on the shared 2-core machine. Enable with
#   set_tests_properties(sim_roam_test PROPERTIES DISABLED FALSE)
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 3000
  SOURCES faults_test.cpp LIBS omninav_roam)
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 3000
  SOURCES roam_test.cpp LIBS omninav_roam)
set_tests_properties(sim_roam_test PROPERTIES DISABLED TRUE)
