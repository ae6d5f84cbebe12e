list(APPEND PEPTFLOW_SIM_SOURCES
  src/sim/camera.cpp
  src/sim/evaluate.cpp
  src/sim/scene.cpp
  src/sim/simulator.cpp
  src/sim/tof.cpp
)
