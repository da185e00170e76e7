#pragma once
// Umbrella header of the HDF5 parts (link grainflow::io): RAII HDF5 wrappers and the XDMF time
// series of particles and fluid grids, plus everything in <grainflow/grainflow.hpp>.
#include <grainflow/grainflow.hpp>
#include <grainflow/io/hdf5.hpp>
#include <grainflow/io/xdmf.hpp>
#include <grainflow/fluid/field_output.hpp>
#include <grainflow/analysis/time_average_output.hpp>
