// One Jacobi step of the incremental potential's internal terms: the per-vertex force residual,
// scaled to a displacement. The network's optional node feature (model/network_config.h).
#pragma once

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

/// Constant per-vertex part of the Jacobi step's diagonal: sum over the vertex's faces of
/// A_f |grad phi_v,f|^2 (m^0: area times squared shape-function gradient), so that the rest
/// StVK stiffness bound of vertex v is thickness (2 mu + lambda) times it (N/m).
Eigen::VectorXd jacobi_stiffness_coefficients(const ClothModel& geometry);

/// step_v = -g_v / (m_v / dt^2 + thickness (2 mu + lambda) c_v) (m) for every vertex v, with g
/// the gradient (J/m) of the stretch, bending and gravity terms of IncrementalPotential at `x`
/// (N x 3, m, world, z up) for `material` (the inertia term's gradient is zero at the inertial
/// guess, where the network evaluates it; collision and friction are left to the body edges),
/// c = `coefficients` (jacobi_stiffness_coefficients). `geometry` gives the rest shape and
/// hinges; its own material only scales its hinge weights, which are rescaled to
/// material.bending. `mass`: N, kg; dt in s; thickness in m; gravity in m/s^2 along -z. Writes
/// N x 3 into *step, resized only when its shape differs. Throws PhysicsError when the sizes
/// disagree or dt or a mass is not > 0.
void jacobi_step(const ClothModel& geometry, const Eigen::VectorXd& coefficients,
                 const Material& material, const Eigen::VectorXd& mass, double thickness,
                 double gravity, double dt, const Points& x, Points* step);

}  // namespace hood_cloth
