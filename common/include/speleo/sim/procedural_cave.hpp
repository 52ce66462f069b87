#pragma once
/// @file procedural_cave.hpp
/// @brief A seeded procedural cave: branching tunnels with rough walls and chambers, closed all round.
///
/// How it is made: a main tunnel is a random walk of 2 m steps from the origin heading +x (yaw wanders,
/// pitch stays within ±9°); side tunnels branch off random points of earlier tunnels at 35–90°; the
/// width along each tunnel follows smooth noise between min_width and max_width (the vertical extent is
/// 0.75 × the width); chambers are ellipsoids wider than the passages at random tunnel points. The rock
/// is the implicit field f(p) = smooth-min over tunnels and chambers of the distance to their surface,
/// plus fractal value noise of amplitude `roughness` × local radius; air is f < 0. The wall is extracted
/// with surface nets on a grid of `cell` metres, which yields a closed (watertight) surface: every ray
/// from inside the cave hits a wall. The same seed and options give the same mesh, bit for bit.
///
/// Spec syntax (the CLI's `--world`): `procedural` or `procedural:key=value,key=value` with keys
/// seed, length, branches, chambers, min_width, max_width, roughness, cell (names as in the struct,
/// without the `_m`). Example: `procedural:seed=3,length=300,branches=5`.

#include <cstdint>
#include <string>

#include "speleo/sim/world.hpp"

namespace speleo::sim {

struct ProceduralCaveOptions {
  std::uint64_t seed = 7;
  double length_m = 300.0;    ///< total centreline length of all tunnels, metres (10..2000)
  int branches = 4;           ///< side tunnels (0..64); they share half the length
  int chambers = 3;           ///< wide rooms along the tunnels (0..64)
  double min_width_m = 1.0;   ///< narrowest passage width
  double max_width_m = 10.0;  ///< widest passage width (chambers reach up to 1.5 × this)
  double roughness = 0.15;    ///< wall relief amplitude as a fraction of the local radius (0..0.4)
  double cell_m = 0.0;        ///< surface grid spacing; 0 = automatic: min(0.4, min_width / 3)

  /// @throws std::invalid_argument naming the field that is out of range.
  void validate() const;
  /// The spec string for these options (round-trips through parse_procedural_spec()).
  [[nodiscard]] std::string to_spec() const;
};

/// Whether @p spec names the procedural world ("procedural" or "procedural:...").
[[nodiscard]] bool is_procedural_spec(const std::string& spec);
/// Parses "procedural[:key=value,...]". @throws io::ReadError("procedural", "key: problem").
[[nodiscard]] ProceduralCaveOptions parse_procedural_spec(const std::string& spec);

/// Builds the cave. World::interior_points holds the tunnel centreline nodes (main tunnel first, from
/// its start at the origin), every one of them in free space.
/// @throws std::invalid_argument when the options are invalid.
[[nodiscard]] World generate_cave(const ProceduralCaveOptions& options = {});

}  // namespace speleo::sim
