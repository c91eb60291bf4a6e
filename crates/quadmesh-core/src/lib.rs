//! quadmesh-core
