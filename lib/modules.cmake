# The library's modules, bottom to top, and the modules each may use (its direct
# dependencies; the include view holds their closure). docs/architecture.md draws this
# graph; scripts/module-graph.py prints it and --check compares it with the includes.
peptflow_module(core)
peptflow_module(io DEPS core LIBS hdf5::hdf5)
peptflow_module(sim DEPS core io)
peptflow_module(reconstruct DEPS core io)
peptflow_module(track DEPS core)
peptflow_module(grid DEPS core)
peptflow_module(power DEPS core io grid)
peptflow_module(dem DEPS core io sim)
peptflow_module(config DEPS core io sim reconstruct track grid power LIBS Boost::program_options)
peptflow_module(pipeline DEPS core io reconstruct track grid power dem config)
peptflow_module(report DEPS core io grid power pipeline)
