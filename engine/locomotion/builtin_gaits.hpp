// Built-in wheel-walking gaits (gait.hpp for the data model and the angle convention).
//
// exomars_table1 — RCAST paper (Bauer, Leung & Barfoot, "Development of a dynamic simulation tool
//   for the ExoMars rover", i-SAIRAS 2005) §2.3, Table 1 "Example Schedule of Events for Wheel
//   Walking", decoded from the PDF extraction (Left 2 / Right 2 = front_left / front_right, Left 1
//   / Right 1 = middle, Rear 1 / Rear 2 = rear_left / rear_right), gait angles = the paper's sign:
//     stage (s)   front legs               middle wheels        rear legs
//     1  0-5      0 -> -45 opposite fork   rolling constraint   0 -> -45 opposite fork
//     2  5-10     -45 -> +45 rolling       no rotation          -45 (hold) no rotation
//     3  10-15    +45 (hold) no rotation   no rotation          -45 -> +45 rolling
//     4  15-20    +45 -> -45 opposite fork rolling constraint   +45 -> -45 opposite fork
//   Stages 1 and 4 pivot the forks backward under planted wheels, which carries the body
//   forward (paper: "the body is pivoted forward by pivoting the forks ... backward"); stage 2
//   steps the front wheels forward, stage 3 the rear ones. "Repeated continuously": stage 4
//   ends at -45 deg but stage 1 starts at 0, so a literal repeat would jump the legs by 45 deg.
//   This gait runs stage 1 ONCE (start_stages) and then cycles {2, 3, 4, 1'} where 1' is
//   stage 1 from its new starting point: the legs hold -45 deg (stage 4 already pivoted the
//   forks back) with stage 1's wheel modes. 1' moves nothing; it keeps the paper's 4 stages
//   and 20 s period, so stage k of cycle n starts at 20 (n - 1) + 5 (k - 1) s as in Table 1.
//   Per cycle the body advances 2 L sin 45 deg (0.35 m for the 0.25 m ExoMars legs).
//
// exoter_side_by_side, exoter_axle_by_axle — ESA's ExoTeR wheel-walking gaits (Azkarate et
//   al., "First Experimental Investigations on Wheel Walking for Improving Triple-Bogie Rover
//   Locomotion Performances", ESA ASTRA 2015: side-by-side "performed best in terms of slip and
//   heading stability" and is the gait of its slope tests, data/README.md). The phase
//   structure is that of ESA's ExoTeR control code (repository ESA-PRL/exoter-exoter_kinematics,
//   src/ExoterWheelwalkingKinematics.cpp): SIDE_BY_SIDE has two phases, the three LEFT wheels
//   step while the right ones stand, then the three right ones; AXLE_BY_AXLE has three, the
//   front pair, then the middle pair, then the rear pair. In every phase the body moves on at
//   the walking speed: the stepping wheels roll forward at (number of phases) x the body speed
//   while the standing wheels stay planted and their legs swing back. Mapping to stages:
//   stepping legs -A -> +A with kinematic_rolling (driven at the planned axle speed, as ESA's
//   code drives them at the kinematic rate; with measured-speed rolling_constraint the free
//   side only lets the body yaw, +-5 deg per phase: 0.2 cm of advance instead of 21 cm in
//   11.25 s, tests/engine/locomotion/locomotion_rover_test.cpp), standing legs swing back with opposite_fork_rotation (the RCAST planted-wheel
//   mode; ESA's code instead sets the standing wheels' drive-joint rate to 0, "locked",
//   which lets a planted wheel roll forward with its fork).
//   ASSUMED (neither the paper nor the code fixes them for the slope runs): amplitude A = 12 deg
//   and the phase time from the paper's 2 cm/s body speed: side-by-side, each phase moves the
//   body 2 L sin A = 5.0 cm (L = 0.12 m, the built-in exoter leg) in 2.5 s, the stepping wheel
//   travels 10 cm (the paper tried 2.5-12.5 cm steps); axle-by-axle, a standing leg swings A
//   per phase, the body moves L sin A = 2.5 cm in 1.25 s, a step is 7.5 cm. A start stage
//   takes the legs from the zero pose to the staggered pose of the cycle (ESA's code likewise
//   starts side-by-side with half a step). Leg angles are relative to the chassis body
//   (leg_angles "chassis_body", gait.hpp): ExoTeR's bogies are parallelograms, and in ESA's
//   kinematics the walking angle is the leg's angle relative to the body.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/locomotion/gait.hpp"

namespace roverlab::locomotion {

/// RCAST paper Table 1 (see the banner).
[[nodiscard]] Gait exomars_table1();
/// ExoTeR side-by-side wheel walking (see the banner; amplitude and timing assumed).
[[nodiscard]] Gait exoter_side_by_side();
/// ExoTeR axle-by-axle wheel walking (see the banner; amplitude and timing assumed).
[[nodiscard]] Gait exoter_axle_by_axle();

/// Names of the built-in gaits, in a stable order.
[[nodiscard]] std::vector<std::string_view> builtin_gait_names();
/// The built-in gait with this name. @throws std::invalid_argument for an unknown name (the
/// message lists the valid ones).
[[nodiscard]] Gait builtin_gait(std::string_view name);
/// Whether a built-in gait has this name.
[[nodiscard]] bool is_builtin_gait(std::string_view name);

}  // namespace roverlab::locomotion
