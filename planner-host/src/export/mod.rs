//! Exports: the MDP and our solution as numpy `.npz` for independent checking ([`npz`]); maps of paths
//! and reachable cells in latitude and longitude ([`map`]) as GeoJSON ([`geojson`]) and KML ([`kml`]).

pub mod geojson;
pub mod kml;
pub mod map;
pub mod npz;
