//! quadmesh-train
