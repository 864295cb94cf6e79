#pragma once
// Umbrella header: the whole efio core.
#include "efio/core/error.hpp"
#include "efio/core/event.hpp"
#include "efio/core/event_buffer.hpp"
#include "efio/core/frame.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/core/memory_source.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/so3.hpp"
#include "efio/core/source.hpp"
#include "efio/core/stamped_pose.hpp"
#include "efio/core/synchronizer.hpp"
#include "efio/core/time.hpp"

#include "efio/camera/bearing_table.hpp"
#include "efio/camera/camera.hpp"
#include "efio/camera/rig.hpp"

#include "efio/events/depth.hpp"
#include "efio/events/event_frame.hpp"
#include "efio/events/motion.hpp"
#include "efio/events/window.hpp"

#include "efio/features/detector.hpp"
#include "efio/features/draw.hpp"
#include "efio/features/frontend.hpp"
#include "efio/features/tracker.hpp"

#include "efio/geometry/ransac.hpp"
#include "efio/geometry/triangulation.hpp"

#include "efio/imu/noise.hpp"
#include "efio/imu/preintegration.hpp"
#include "efio/imu/propagation.hpp"
#include "efio/imu/static_init.hpp"

#include "efio/io/calibration.hpp"
#include "efio/io/parse.hpp"
#include "efio/io/trajectory.hpp"
