# The event-camera simulator: scenes, trajectories, events, frames, IMU.
efio_add_plugin(sim SOURCES src/texture.cpp src/scene.cpp src/scene_yaml.cpp src/simulator.cpp src/suite.cpp)
