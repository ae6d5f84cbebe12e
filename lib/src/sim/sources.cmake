list(APPEND PEPTFLOW_SIM_SOURCES
  src/sim/camera.cpp
  src/sim/evaluate.cpp
  src/sim/generator.cpp
  src/sim/producer.cpp
  src/sim/ring.cpp
  src/sim/scene.cpp
  src/sim/simulator.cpp
  src/sim/truth.cpp
  src/sim/tof.cpp
)
