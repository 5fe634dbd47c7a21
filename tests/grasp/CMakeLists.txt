# Grasp metrics tests (tests grasp/*). Reference values from pong-math.md, GLPK cross-checks, Monte
# Carlo soundness of L_fc, finite-difference gradient checks, bad input and the `pong grasp eval` CLI.
pong_add_test(grasp_test
  SOURCES reference_test.cpp lp_test.cpp gradient_test.cpp input_test.cpp
  LIBS pong_grasp pong_core)
# The Monte Carlo soundness run (2000 random grasps) in its own binary so it can run in parallel.
pong_add_test(grasp_soundness_test SOURCES soundness_test.cpp LIBS pong_grasp)
# input_test.cpp runs the `pong grasp eval` command through the binary (PONG_BINARY).
if(TARGET pong)
  add_dependencies(grasp_test pong)
endif()
# Synthesis building blocks: the fingertip contact on implicit surfaces and its derivatives.
pong_add_test(grasp_fingertip_contact_test SOURCES fingertip_contact_test.cpp LIBS pong_synthesis)
# Robot model, kinematics (KDL is the reference), collision distances and IK.
if(TARGET pong_robot)
  find_library(PONG_KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
  find_library(PONG_OROCOS_KDL_LIBRARY NAMES orocos-kdl REQUIRED)
  pong_add_test(robot_kinematics_test SOURCES robot_kinematics_test.cpp robot_model_test.cpp
    LIBS pong_robot ${PONG_KDL_PARSER_LIBRARY} ${PONG_OROCOS_KDL_LIBRARY})
  pong_add_test(robot_collision_test SOURCES robot_collision_test.cpp LIBS pong_robot)
  pong_add_test(robot_ik_test SOURCES robot_ik_test.cpp LIBS pong_robot)
endif()
# Grasp synthesis on analytic objects (SLSQP, independent constraint check, determinism).
pong_add_test(grasp_synthesis_test SOURCES synthesis_test.cpp ${PROJECT_SOURCE_DIR}/tests/capture/test_meshes.cpp
  LIBS pong_synthesis)
if(TARGET pong)
  add_dependencies(grasp_synthesis_test pong)  # the command test runs the binary
endif()
# Initial guesses: the low-object approach setting (top_down / sides), determinism, bad options.
pong_add_test(grasp_initial_guess_test SOURCES initial_guess_test.cpp ${PROJECT_SOURCE_DIR}/tests/capture/test_meshes.cpp
  LIBS pong_synthesis)
# The support constraint of synthesis (ours): its equivalent form, values and gradients, bad settings,
# and a box grasped from above without its steep top-edge contacts.
pong_add_test(grasp_support_test SOURCES support_test.cpp ${PROJECT_SOURCE_DIR}/tests/capture/test_meshes.cpp
  LIBS pong_synthesis)
