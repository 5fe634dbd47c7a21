# pong_execute: the execute stage. From a ranked grasp (grasp/grasps.json) to
#  - a MuJoCo simulation of the paper's shaky pickup (Sec. IV-C, eqs. 14-15) on the object's convex pieces,
#    the MJCF generated from the same RobotModel the grasp was planned with (simulation.md);
#  - a pick trajectory for FR3 + Allegro (OMPL RRTConnect, FCL distances, own time parameterisation) and its
#    export for ROS JointTrajectory / Allegro joint_cmd (pipeline.md);
#  - rendered frames of the simulated pick (MuJoCo + headless OSMesa).
find_package(mujoco REQUIRED)        # Debian libmujoco-dev 2.2.2 -> mujoco::mujoco
find_package(ompl REQUIRED)          # not pkg-config: it injects -std=c++14 and a bogus -L (robot.md)
find_library(PONG_OSMESA_LIBRARY NAMES OSMesa REQUIRED)
find_library(PONG_EXEC_URDFDOM_LIBRARY NAMES urdfdom_model REQUIRED)
find_path(PONG_EXEC_URDFDOM_INCLUDE_DIR urdf_parser/urdf_parser.h PATH_SUFFIXES urdfdom REQUIRED)
find_path(PONG_EXEC_URDFDOM_HEADERS_INCLUDE_DIR urdf_model/model.h PATH_SUFFIXES urdfdom_headers REQUIRED)

add_library(pong_execute
  grasp_input.cpp       # grasps.json (format pong.grasps v1) + convex pieces, validated against the robot
  squeeze.cpp           # eq. 14 squeeze targets and the fingertip IK giving q_new (eq. 15 set-points)
  holding_forces.cpp    # fingertip forces carrying the weight with the largest friction reserve (GLPK LP)
  mjcf.cpp              # MJCF generated from a RobotModel + URDF inertials, object pieces, table
  simulation.cpp        # the shaky pickup in MuJoCo and the FRoGGeR success test
  render.cpp            # offscreen frames (OSMesa) of a simulated pick
  trajectory.cpp        # pick trajectory: OMPL RRTConnect + FCL validity, trapezoidal time parameterisation, checks
  trajectory_export.cpp # trajectory.csv / trajectory.json (ROS JointTrajectory + Allegro joint_cmd)
  execute_stage.cpp     # the driver's entry point (run dir in, execute/ out) and `pong execute simulate`
)
target_include_directories(pong_execute PUBLIC ${PONG_SOURCE_ROOT})
target_include_directories(pong_execute SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS} ${PONG_EXEC_URDFDOM_INCLUDE_DIR}
                           ${PONG_EXEC_URDFDOM_HEADERS_INCLUDE_DIR} ${PONG_GLPK_INCLUDE_DIR})
target_link_libraries(pong_execute
  PUBLIC pong_robot pong_surface pong_datasets pong_core Eigen3::Eigen
  PRIVATE mujoco::mujoco opencv_imgcodecs ${OMPL_LIBRARIES} ${PONG_OSMESA_LIBRARY} ${PONG_EXEC_URDFDOM_LIBRARY} ${PONG_GLPK_LIBRARY}
          pong_warnings)

# The `pong execute ...` subcommands.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/commands.cpp)
  add_library(pong_execute_commands commands.cpp)
  target_link_libraries(pong_execute_commands PUBLIC pong_execute CLI11::CLI11 PRIVATE pong_warnings)
endif()
