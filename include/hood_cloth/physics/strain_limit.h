// Strain limiting (Provot 1995, "Deformation constraints in a mass-spring model"): a position
// correction after a step that shortens every mesh edge stretched beyond a bound, the classic
// guard of explicit and learned cloth steps against runaway stretch. It is not the implicit
// step: it moves vertices off the incremental potential's minimum wherever it acts.
#pragma once

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/cloth.h"

namespace hood_cloth {

/// What limit_edge_stretch() did.
struct StrainLimitReport {
  int iterations = 0;             ///< sweeps run (0: no edge was over the bound)
  int corrected_edges = 0;        ///< edges over the bound before the first sweep
  double max_stretch_before = 0;  ///< their largest (l / l_rest - 1); 0 when none
};

/// Shortens each mesh edge of `cloth` longer than (1 + max_stretch) times its rest length back to
/// that length, over-relaxed (by 1.5: it ends half its excess below the bound, which a bound
/// allows, and the sweeps converge several times faster), moving its two ends along the edge in
/// proportion to their inverse lumped masses (a pinned vertex does not move; an edge between two
/// pinned vertices is left as it is), Gauss-Seidel over the edges in `cloth.topology.edges` order,
/// for up to `max_iterations` sweeps or until a sweep finds no edge over the bound by more than
/// 1e-4 of its rest length (each shortening stretches its neighbours a little: a cloth pulled far
/// from its pins needs many sweeps, and the cap can leave edges over the bound). Compressed edges
/// are left alone (buckling is the cloth's, not an error). `x`: N x 3 positions (m), changed in
/// place. max_stretch: dimensionless, > 0; max_iterations >= 1. No allocation. Throws Error on a
/// wrong size of `x` or a bound out of range.
StrainLimitReport limit_edge_stretch(const ClothModel& cloth, double max_stretch,
                                     int max_iterations, Points& x);

}  // namespace hood_cloth
