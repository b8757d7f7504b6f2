# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 1500
  SOURCES faults_test.cpp LIBS omninav_roam)
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 900
  SOURCES roam_test.cpp LIBS omninav_roam)
