list(APPEND PEPTFLOW_TRACK_SOURCES
  src/track/assignment.cpp
  src/track/filter.cpp
  src/track/link.cpp
  src/track/relink.cpp
  src/track/velocity.cpp
  src/track/circle.cpp
  src/track/track.cpp
  src/track/options.cpp
  src/track/periodic.cpp
)
