# tests/sim: end to end in the simulator (label sim). Each test is deterministic (SimClock,
# seeded people, noise and slip) and bounded in simulated time.
#
# sim_faults_test runs the nine fault scenarios of daemon/bench/roam_faults.h on the small world
# with four taught nodes (`omninav-bench faults` runs the same and prints the README table). A
# complete run took 3 min 0 s wall / 1 min 54 s user CPU on the shared 2-core machine at load
# 4-6 (session 4); the timeout leaves 5x that.
omninav_add_test(sim_faults_test LABELS sim TIMEOUT 900
  SOURCES faults_test.cpp LIBS omninav_roam)
# sim_roam_test teaches small.json (6 nodes) and roams to 2 random targets, twice with the same
# seed, and compares the runs (results, trajectory, phase log); a cheap second test checks that
# another seed gives another teaching drive. The deterministic pair took 9 min 23 s wall /
# 1 min 5 s user + 19 s sys CPU at load 14-17 (session 4).
omninav_add_test(sim_roam_test LABELS sim TIMEOUT 1800
  SOURCES roam_test.cpp LIBS omninav_roam)
# sim_contact_rule_test: the rule that attributes a contact with a walker to the robot or to the
# walker (unit: no simulation runs).
omninav_add_test(sim_contact_rule_test LABELS unit
  SOURCES contact_rule_test.cpp LIBS omninav_roam)
# sim_near_person_test: the roam's stereo head puts a person standing close in front into the
# obstacle grid (three rendered frames per distance, about a second).
omninav_add_test(sim_near_person_test LABELS sim
  SOURCES near_person_test.cpp LIBS omninav_roam)
