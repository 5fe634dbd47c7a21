# Execute stage tests (tests execute/*): MJCF generation against the RobotModel, the squeeze targets (eq. 14),
# the pickup simulation (a holding grasp, a no-contact grasp, determinism), bad inputs.
pong_add_test(execute_sim_test SOURCES test_grasps.cpp simulation_test.cpp input_test.cpp squeeze_test.cpp LIBS pong_execute pong_datasets)
pong_add_test(execute_trajectory_test SOURCES test_grasps.cpp trajectory_test.cpp stage_test.cpp LIBS pong_execute pong_datasets)
# `pong execute run` (execute/commands.cpp) in-process: flags -> stage config, sim.json, bad flags.
if(TARGET pong_execute_commands)
  pong_add_test(execute_command_test SOURCES test_grasps.cpp command_test.cpp LIBS pong_execute_commands pong_datasets)
endif()
