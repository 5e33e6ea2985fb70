//! The sea the ships move in, apart from the ships: current and wind ([`disturbance`]), static
//! obstacles ([`obstacles`]) and the spatial grid behind neighbour queries ([`spatial`]).
//!
//! Uses only the shared files (`angle`, `bounds`, `error`) and the geometry crate; the scenario
//! schema names these types, so nothing here may use `scenario` or anything above it.

pub mod disturbance;
pub mod obstacles;
pub mod spatial;
