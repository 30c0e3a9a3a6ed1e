# End-to-end tests through the real executables of every module.
rigcal_add_test(system_fake_rig_replay_test COST 125 SOURCES fake_rig_replay_test.cc LIBS rigcal::calib
  LABELS "system;integration" TIMEOUT 1200)
target_compile_definitions(system_fake_rig_replay_test PRIVATE
  RIGCAL_SIM_EXE="$<TARGET_FILE:rigcal-sim>" RIGCAL_RUN_EXE="$<TARGET_FILE:rigcal-run>"
  RIGCAL_ACQUIRE_EXE="$<TARGET_FILE:rigcal-acquire>" RIGCAL_CTL_EXE="$<TARGET_FILE:rigcal-ctl>")
add_dependencies(system_fake_rig_replay_test rigcal-sim rigcal-run rigcal-acquire rigcal-ctl)
