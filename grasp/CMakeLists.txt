# pong_grasp: grasp metrics. Contact model and friction pyramids, the min-weight metric l* (FRoGGeR),
# Ferrari-Canny (qhull), the PONG lower bound L_fc on the probability of force closure with analytic
# gradients, curvature -> sigma, a Monte Carlo estimator of P_fc, and a GLPK reference path.
# GLPK and qhull are private dependencies: no public header includes them.
find_library(PONG_GLPK_LIBRARY NAMES glpk REQUIRED)
find_path(PONG_GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_package(Qhull CONFIG REQUIRED)

add_library(pong_grasp
  contact_model.cpp     # contacts, tangent frames, generators, basis wrenches (eqs. 5-6)
  dense_simplex.cpp     # small dense LP solver (two-phase tableau) and the warm-started ray shooter
  min_weight.cpp        # l*, lbar*, force-closure test, envelope-theorem gradient
  ferrari_canny.cpp     # L1 Ferrari-Canny epsilon via qhull
  vlp.cpp               # the VLP batch (eqs. 11, 26-27) solved by ray shooting
  gaussian_polygon.cpp  # Prop. 1 with Gauss-Legendre quadrature and its derivatives
  pong_bound.cpp        # L_fc (eq. 4) and its gradient
  monte_carlo.cpp       # Monte Carlo estimate of P_fc (eq. 2)
  glpk_reference.cpp    # the straightforward GLPK path (reference and benchmark baseline)
  grasp_json.cpp        # grasps.json in, metrics.json out
)
target_include_directories(pong_grasp PUBLIC ${PONG_SOURCE_ROOT})
target_include_directories(pong_grasp SYSTEM PRIVATE ${PONG_GLPK_INCLUDE_DIR})
target_link_libraries(pong_grasp
  PUBLIC pong_core Eigen3::Eigen
  PRIVATE ${PONG_GLPK_LIBRARY} Qhull::qhull_r pong_warnings)

# The `pong grasp ...` subcommands.
add_library(pong_grasp_commands commands.cpp)
target_link_libraries(pong_grasp_commands PUBLIC pong_grasp pong_synthesis CLI11::CLI11 PRIVATE pong_warnings)

# pong_robot: the robot model for grasp synthesis (urdfdom), own forward kinematics / Jacobians (KDL is the
# test reference), FCL signed distances, fingertip IK. Shipped robot files: datasets/robots/.
find_package(fcl 0.7 CONFIG REQUIRED)  # not pkg-config: it injects -std=c++11 (robot.md)
find_library(PONG_URDFDOM_MODEL_LIBRARY NAMES urdfdom_model REQUIRED)
find_path(PONG_URDFDOM_INCLUDE_DIR urdf_parser/urdf_parser.h PATH_SUFFIXES urdfdom REQUIRED)
find_path(PONG_URDFDOM_HEADERS_INCLUDE_DIR urdf_model/model.h PATH_SUFFIXES urdfdom_headers REQUIRED)
add_library(pong_robot
  robot_model.cpp       # URDF + RobotConfig, validation, configuration order, shapes, self pairs
  kinematics.cpp        # FK, point / angular Jacobians, SO(3) helpers (FreeHand palm pose)
  collision.cpp         # signed distances robot vs object pieces / table / itself (FCL, libccd GJK/EPA)
  ik.cpp                # fingertip IK (damped least squares, projected joint limits)
)
target_include_directories(pong_robot PUBLIC ${PONG_SOURCE_ROOT})
target_include_directories(pong_robot SYSTEM PRIVATE ${PONG_URDFDOM_INCLUDE_DIR} ${PONG_URDFDOM_HEADERS_INCLUDE_DIR})
target_compile_definitions(pong_robot PRIVATE PONG_ROBOT_DIR="${PONG_SOURCE_ROOT}/datasets/robots")
target_link_libraries(pong_robot
  PUBLIC pong_core Eigen3::Eigen
  PRIVATE ${PONG_URDFDOM_MODEL_LIBRARY} fcl pong_warnings)

# Grasp synthesis (problem 13): fingertip contacts on the implicit surface, the problem's objective and
# constraints with gradients in q, initial guesses, NLopt SLSQP, the grasp stage (grasps.json).
find_package(NLopt CONFIG REQUIRED)  # Debian libnlopt-dev: NLopt::nlopt (C API)
add_library(pong_synthesis
  fingertip_contact.cpp # fingertip sphere vs implicit surface: contact, normal, frame, sigmas, d/dcentre
  synthesis_problem.cpp # objective (L_fc / lbar* / Ferrari-Canny) and constraints (13c-e) in q
  initial_guess.cpp     # FRoGGeR's bounding-box heuristic + fingertip IK
  synthesis.cpp         # SLSQP solves with a wall-clock limit, resampling, the independent check
  robot_scene.cpp       # meshes of the robot's collision shapes (scene files, previews)
  synthesis_stage.cpp   # the grasp stage: surface folder / object -> grasps.json, scene.ply, preview.png
)
target_include_directories(pong_synthesis PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_synthesis PUBLIC pong_grasp pong_robot pong_surface PRIVATE pong_capture NLopt::nlopt pong_warnings)
