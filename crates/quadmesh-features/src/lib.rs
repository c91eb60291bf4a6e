//! quadmesh-features
