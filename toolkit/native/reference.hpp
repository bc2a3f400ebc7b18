// The joint reference on a time grid (toolkit/task/ik/grid.py), compiled.
#pragma once

#include <nanobind/nanobind.h>

// Adds the reference's functions to the extension module (called by its NB_MODULE).
void bind_reference(nanobind::module_& m);
