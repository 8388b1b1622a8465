//! The eye's motion as plain functions of time, parameters and random draws, with no ECS in them: the
//! pupil ([`pupil`]), the lids ([`lids`]), the lens's spring grid and its particles ([`lens`]) and the
//! vitreous body ([`vitreous`]). The systems in `systems/` adapt them to the world, one call per entity.

pub mod lens;
pub mod lids;
pub mod pupil;
pub mod vitreous;
