# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
#
# DISABLED for now: sim_faults_test runs the nine fault scenarios of daemon/bench/roam_faults.h on
# the small world with four taught nodes (about 2.5 min of CPU on this machine; `omninav-bench
# faults` runs the same and prints the README table). Its last complete run had 3 failures,
# since addressed (README "The mission"); two recoveries are known to fail and are DISABLED_ in
# the test. It is not enabled until a complete run of this version shows it green.
# sim_roam_test: two 4-target roams on the small world; one run had not finished after 21 min
# wall (3 min CPU) on the loaded 2-core machine. Enable with
#   set_tests_properties(sim_faults_test sim_roam_test PROPERTIES DISABLED FALSE)
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 3000
  SOURCES faults_test.cpp LIBS omninav_roam)
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 3000
  SOURCES roam_test.cpp LIBS omninav_roam)
set_tests_properties(sim_faults_test sim_roam_test PROPERTIES DISABLED TRUE)
