# The CLI: a thin shell over the library, one file per command.
add_executable(peptflow_cli
  main.cpp
  interrupt.cpp
  cli_options.cpp
  read_flags.cpp
  command_info.cpp
  command_convert.cpp
  command_bench.cpp
  command_reconstruct.cpp
  command_simulate.cpp
  command_track.cpp
  command_power.cpp
  command_bin.cpp
  command_merge.cpp
  command_export_vtk.cpp
)
set_target_properties(peptflow_cli PROPERTIES OUTPUT_NAME peptflow)
target_link_libraries(peptflow_cli PRIVATE peptflow::peptflow Boost::program_options fmt::fmt
                      peptflow_warnings)
install(TARGETS peptflow_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
