//! quadmesh-nn
