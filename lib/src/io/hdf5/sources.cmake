# The HDF5 schema (peptflow-1): private RAII handles, schema/attributes, reader, writer.
list(APPEND PEPTFLOW_IO_SOURCES
  src/io/hdf5/hdf5_schema.cpp
  src/io/hdf5/hdf5_table.cpp
  src/io/hdf5/hdf5_reader.cpp
  src/io/hdf5/hdf5_writer.cpp
  src/io/hdf5/hdf5_columns.cpp
)
