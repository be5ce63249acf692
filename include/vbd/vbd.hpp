/// \file
/// Umbrella header: everything a user of the CPU solver needs.
#pragma once

#include "vbd/config.hpp"
#include "vbd/core/error.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/core/pose.hpp"
#include "vbd/core/simd.hpp"
#include "vbd/core/types.hpp"
#include "vbd/energy/material.hpp"
#include "vbd/energy/neo_hookean_tet.hpp"
#include "vbd/energy/spring.hpp"
#include "vbd/energy/stvk_tet.hpp"
#include "vbd/math/small_matrix.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/mesh/mesh.hpp"
#include "vbd/solver/coloring.hpp"
#include "vbd/solver/model.hpp"
#include "vbd/solver/queries.hpp"
#include "vbd/solver/settings.hpp"
#include "vbd/solver/solver.hpp"
