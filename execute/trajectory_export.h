// Export of a pick trajectory for the hardware (pipeline.md, simulation.md):
//  trajectory.csv   header comment lines (# units, joint order, rate), then the column line
//                   "t,fr3_joint1,...,fr3_joint7,joint_0.0,...,joint_15.0" and one row per sample:
//                   t in s, positions in rad, RobotModel joint order.
//  trajectory.json  {"format":"pong.trajectory","version":1,"units":{...},"duration_s",
//                    "arm": a trajectory_msgs/JointTrajectory as JSON (joint_names = the arm joints, points with
//                           positions / velocities / accelerations (rad, rad/s, rad/s^2) and time_from_start
//                           {secs, nsecs}), 1:1 with the ROS message (header.frame_id = the URDF root link);
//                    "hand": the Allegro joint_cmd stream (sensor_msgs/JointState by index: the driver ignores
//                           names) at hand_rate_hz: "name" (16, driver order index-middle-ring-thumb),
//                           "t_s" and "position" [[16] per sample];
//                    "phases": [{name, t_start_s, t_end_s}], "settings", "check"}
#pragma once

#include <filesystem>

#include "datasets/core/json_io.h"
#include "execute/trajectory.h"

namespace pong::execute {

std::string trajectory_csv(const grasp::RobotModel& model, const PickTrajectory& traj, const TrajectoryOptions& options);
Json trajectory_json(const grasp::RobotModel& model, const PickTrajectory& traj, const TrajectoryOptions& options,
                     double hand_rate_hz, const TrajectoryCheck& check);
// Writes both files into dir atomically.
void write_trajectory(const std::filesystem::path& dir, const grasp::RobotModel& model, const PickTrajectory& traj,
                      const TrajectoryOptions& options, double hand_rate_hz, const TrajectoryCheck& check);

}  // namespace pong::execute
