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

# Startup cost: Debian's libhdf5.so needs ~35 further shared libraries (curl, ssl, ldap,
# krb5, for its S3 driver, which peptflow never opens); the dynamic loader spends 10-15 ms
# of CPU mapping and relocating them in every run (`peptflow --version`: 15-19 ms against
# 5 ms). Where the static archive is installed beside it (libhdf5-dev ships it), the CLI
# links that instead: the linker takes only the objects used, without the S3 driver, so
# only libsz/libaec and zlib remain; --as-needed then drops the unused libhdf5.so.
option(PEPTFLOW_STATIC_HDF5 "Link the peptflow executable with the static HDF5 archive if present" ON)
if(PEPTFLOW_STATIC_HDF5 AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(peptflow_hdf5_archive "")
  foreach(lib IN LISTS HDF5_C_LIBRARIES)
    if(lib MATCHES "libhdf5(_serial)?\\.so$")
      string(REGEX REPLACE "\\.so$" ".a" candidate "${lib}")
      if(EXISTS "${candidate}")
        set(peptflow_hdf5_archive "${candidate}")
      endif()
    endif()
  endforeach()
  find_library(PEPTFLOW_SZ_LIBRARY sz)
  find_library(PEPTFLOW_Z_LIBRARY z)
  if(peptflow_hdf5_archive AND PEPTFLOW_SZ_LIBRARY AND PEPTFLOW_Z_LIBRARY)
    message(STATUS "peptflow CLI: static HDF5 ${peptflow_hdf5_archive}")
    target_link_libraries(peptflow_cli PRIVATE ${peptflow_hdf5_archive} ${PEPTFLOW_SZ_LIBRARY}
                          ${PEPTFLOW_Z_LIBRARY} ${CMAKE_DL_LIBS} m)
    target_link_options(peptflow_cli PRIVATE -Wl,--as-needed)
    # The shared HDF5's folder would stay in the build tree's RUNPATH, and the dynamic
    # loader would search it (and its hwcaps subfolders) for every library first: ~100
    # failed opens per run. Every library the executable needs is in the system folders.
    set_target_properties(peptflow_cli PROPERTIES SKIP_BUILD_RPATH ON)
  endif()
endif()
