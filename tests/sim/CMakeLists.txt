# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
#
# sim_faults_test runs the nine fault scenarios of daemon/bench/roam_faults.h on the small world
# with four taught nodes (`omninav-bench faults` runs the same and prints the README table). A
# complete run took 3 min 0 s wall / 1 min 54 s user CPU on the shared 2-core machine at load
# 4-6 (session 4); the timeout leaves 5x that.
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 900
  SOURCES faults_test.cpp LIBS omninav_roam)
# DISABLED: sim_roam_test, two 4-target roams on the small world; one run had not finished after
# 21 min wall (3 min CPU) on the loaded 2-core machine. Enable with
#   set_tests_properties(sim_roam_test PROPERTIES DISABLED FALSE)
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 3000
  SOURCES roam_test.cpp LIBS omninav_roam)
set_tests_properties(sim_roam_test PROPERTIES DISABLED TRUE)
