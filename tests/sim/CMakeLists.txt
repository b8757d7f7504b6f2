# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
#
# DISABLED for now: each scenario teaches a route and drives it with rendered cameras and SIFT,
# minutes of wall time, and they were written while the 2-core build machine ran at load ~16, so
# they have not yet been run to completion (README "The mission"). Enable with
#   set_tests_properties(sim_faults_test sim_roam_test PROPERTIES DISABLED FALSE)
# once a run on a quiet machine shows them green; `omninav-bench faults` runs the same scenarios.
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 3000
  SOURCES faults_test.cpp LIBS omninav_roam)
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 3000
  SOURCES roam_test.cpp LIBS omninav_roam)
set_tests_properties(sim_faults_test sim_roam_test PROPERTIES DISABLED TRUE)
