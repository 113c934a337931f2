// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Umbrella header of the touchless engine.
#include "touchless/attitude.hpp"
#include "touchless/control.hpp"
#include "touchless/errors.hpp"
#include "touchless/geometry.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/orbit.hpp"
