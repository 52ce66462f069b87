#pragma once
/// @file sdf_world.hpp
/// @brief Gazebo SDF worlds (and single-model SDF files) as one triangle mesh.
///
/// What is read:
///  - `<world>`'s `<model>` (nested models too) and `<include>` (`<uri>model://NAME</uri>`, optional
///    `<name>` and `<pose>`; the included folder's model.config names its SDF file, else model.sdf);
///  - `<pose>` of model, link, visual and collision: "x y z roll pitch yaw" (R = Rz(yaw) Ry(pitch)
///    Rx(roll); exactly six numbers, `degrees="true"` honoured), each relative to its parent;
///  - per link the `<visual>` geometry (the `<collision>` geometry only where a link has no visual):
///    `<mesh>` (`<uri>`, `<scale>`), `<box>`, `<plane>` (only with include_planes), `<sphere>`,
///    `<cylinder>`;
///  - `<state>`: a model's state `<pose>` replaces the model's pose, a link's state `<pose>` is the
///    link's pose in the world frame (as Gazebo saves it) and replaces the chained pose;
///  - URIs `model://NAME/rest` (searched in the model path, see WorldLoadOptions), `file://` and paths
///    relative to the SDF file.

#include <filesystem>

#include "speleo/sim/world.hpp"

namespace speleo::sim {

/// @throws io::ReadError naming the file and the element: malformed XML, no `<world>` or `<model>`, a
///         pose without exactly six numbers, a missing model (unless skip_missing), a bad mesh, no
///         geometry at all.
[[nodiscard]] World load_sdf_world(const std::filesystem::path& path, const WorldLoadOptions& options = {});

}  // namespace speleo::sim
