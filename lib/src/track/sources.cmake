list(APPEND PEPTFLOW_TRACK_SOURCES
  src/track/assignment.cpp
  src/track/filter.cpp
  src/track/link.cpp
  src/track/velocity.cpp
  src/track/circle.cpp
  src/track/track.cpp
)
