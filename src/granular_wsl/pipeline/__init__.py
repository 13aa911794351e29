"""The only layer that knows the configuration, files and provenance: config validation and
scene resolution, scene -> physics objects, HDF5/CSV I/O, the vibrometer recordings' file format,
provenance stamps and the scripts' logger. Imports every other layer."""
