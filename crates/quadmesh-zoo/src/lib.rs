//! quadmesh-zoo: the embedded creature dataset generator.
