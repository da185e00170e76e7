#pragma once
// Umbrella header: the whole library except HDF5 output (include <grainflow/io.hpp> for that).
#include <grainflow/core/error.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
