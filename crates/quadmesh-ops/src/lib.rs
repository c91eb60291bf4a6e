//! quadmesh-ops
