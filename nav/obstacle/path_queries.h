// Queries on an ObstacleSnapshot: the distance to the first obstacle along a commanded path, the
// nearest obstacle in a bearing sector, the contour-following command, the avoidance side, the
// speed scale near obstacles and the pan target of the stereo head.
//
// All of these are allocation-free, bounded in time (a few thousand cell look-ups) and pure:
// the control thread calls them inside the state machine's step; tests call them directly.
// Poses are in the odometry frame, the same frame as the snapshot.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <limits>

#include "nav/obstacle/obstacle_snapshot.h"
#include "nav/obstacle/pose2.h"

namespace omninav::obstacle {

inline constexpr double kNoObstacle = std::numeric_limits<double>::infinity();

struct Twist {
  double v_mps = 0;
  double w_radps = 0;
};

// Which cells a query counts: all occupied ones, or only the moving ones
// (ObstacleSnapshot::moving).
enum class CellKind { kOccupied, kMoving };

// Occupied cells whose centres lie within radius_m of (cx_m, cy_m) (odometry frame), counting
// stops at stop_at (1: "is anything there"). Only the disc's bounding cells are visited.
int OccupiedCellsInDisc(const ObstacleSnapshot& grid, double cx_m, double cy_m, double radius_m,
                        int stop_at = std::numeric_limits<int>::max(),
                        CellKind kind = CellKind::kOccupied);

// Distance (m) the robot centre travels along the arc of (v, w) before a corridor of
// `half_width_m` either side of the path meets an occupied cell; kNoObstacle if the corridor is
// clear for `lookahead_m`. Moving backwards (v < 0) sweeps the arc behind the robot. Turning in
// place (|v| tiny) checks only the disc of radius half_width_m: 0 if it holds an obstacle.
double DistanceAlongArc(const ObstacleSnapshot& grid, const Pose2& robot, double v_mps,
                        double w_radps, double half_width_m, double lookahead_m);

// Range (m, from the robot centre) of the nearest occupied cell whose robot-frame bearing lies
// in [min_bearing_rad, max_bearing_rad] (both in (-pi, pi], min <= max) within max_range_m;
// kNoObstacle if none.
double NearestInSector(const ObstacleSnapshot& grid, const Pose2& robot, double min_bearing_rad,
                       double max_bearing_rad, double max_range_m,
                       CellKind kind = CellKind::kOccupied);

// Speed factor in [0, 1]: 0 at or below stop_m, 1 at or beyond slow_m, linear in between. The
// trajectory constraint of the cost map: the state machine scales its forward speed by this.
double SpeedScaleForClearance(double distance_m, double stop_m, double slow_m);

struct ContourParams {
  double follow_distance_m = 0.5;  // obstacle-to-centre distance kept on the chosen side
  double speed_mps = 0.15;         // forward speed while following
  double gain_radps_per_m = 2.5;   // turn rate per metre of distance error
  double max_turn_radps = 0.8;
  double front_stop_m = 0.45;    // obstacle this close ahead: turn away in place
  double front_slow_m = 0.9;     // ... closer than this: slow down
  double sense_range_m = 1.2;    // beyond this the obstacle on the side counts as lost
  double lost_turn_radps = 0.4;  // turn toward the side when lost (rounds a corner)
};

// Contour following: keeps the obstacle on `side` (+1 = robot's left, -1 = right) at
// follow_distance_m, turns away in place if something is close ahead, and curves toward the side
// when the contour is lost (to go round a corner of the obstacle).
Twist ContourFollowCommand(const ObstacleSnapshot& grid, const Pose2& robot, int side,
                           const ContourParams& params);

// The turn rate in [w_lo_radps, w_hi_radps] (either order) nearest w_desired_radps whose arc at
// v_mps keeps a corridor of half_width_m free for free_path_m, searched in 0.1 rad/s steps
// outward from the desired rate (clamped into the range); NaN if no arc in the range is free.
// At most ~2 * range / 0.1 arc checks: bounded and allocation-free (control thread).
double NearestFreeTurnRate(const ObstacleSnapshot& grid, const Pose2& robot, double v_mps,
                           double w_desired_radps, double w_lo_radps, double w_hi_radps,
                           double half_width_m, double free_path_m);

// Which side to keep the obstacle on when avoidance starts: the robot passes on the side whose
// escape rays (straight, 30/60/90 degrees off the heading, corridor half_width_m, up to
// lookahead_m) are clearer in total; on a tie it passes on the side of the target
// (target_bearing_rad, robot frame). Returns +1 (obstacle kept on the left) or -1 (on the right).
int ChooseAvoidanceSide(const ObstacleSnapshot& grid, const Pose2& robot, double target_bearing_rad,
                        double half_width_m, double lookahead_m);

// Pan angle for the stereo head so that it looks where the commanded motion takes the robot in
// `lookahead_s`: the bearing of the point reached on the (v, w) arc, or the turn direction when
// turning in place; clamped to +-max_pan_rad. Zero when the robot is still or reversing (the
// head cannot look behind).
double DesiredPanRad(double v_mps, double w_radps, double lookahead_s, double max_pan_rad);

}  // namespace omninav::obstacle
