//! The eye as ECS data: its parts as components ([`components`]), the world's shared state as resources
//! ([`resources`]), the derived constants of each model ([`params`]), and the spawning of one eye from a
//! config ([`spawn`]).

pub mod components;
pub mod params;
pub mod resources;
pub mod spawn;
