//! The eye as ECS data: its parts as components ([`components`]), the world's shared state as resources
//! ([`resources`]) and the derived constants of each model ([`params`]). The
//! entities are spawned from a config in [`crate::schedule::spawn`].

pub mod components;
pub mod params;
pub mod resources;
