"""The versioned HDF5 artifact store."""
