//! Vessel and traffic simulation for searoom: pure Rust, deterministic, no Python.
//!
//! Frame: x east, y north, headings counter-clockwise from east (ENU), as in the geometry crate
//! (re-exported as [`geometry`]); starboard is clockwise. Mariners' clockwise bearings appear
//! only through [`angle`].
//!
//! Modules from the bottom up; each uses only those before it (its module doc names which):
//! `angle`, `bounds`, `error` (shared) < [`vessel`] < [`colreg`] < [`sea`] < [`shield`] <
//! [`scenario`] < [`traffic`] < [`world`] < [`env`](mod@env) < [`batch`], [`multi`] (several
//! learning ships in one world, and their batch).

pub use searoom_geometry as geometry;

/// A vector in the plane (m or m/s, east/north).
pub use searoom_geometry::Vec2;

pub mod angle;
pub mod batch;
pub mod bounds;
pub mod colreg;
pub mod env;
mod error;
pub mod multi;
pub mod scenario;
pub mod sea;
pub mod shield;
pub mod traffic;
pub mod vessel;
pub mod world;

pub use batch::columns::{CountColumn, FlagColumn, FloatColumn, OutcomeColumns};
pub use batch::{Autoreset, Batch, BatchError};
pub use colreg::audit::{AuditConfig, EncounterVerdict, Track, Verdict, audit};
pub use colreg::{Assessment, ColregConfig, Encounter, EncounterTracker, Pose};
pub use env::observation::{feature_names, observation_len};
pub use env::reward::{
    ColregRewardConfig, REWARD_TERMS, RewardTermInfo, RewardTerms, RewardWeights, RuleViolations,
};
pub use env::{
    Action, ActionKind, DISCRETE_ACTIONS, Env, EnvConfig, EnvError, EnvState, EventSummary,
    FilterInput, FilterReport, StepOutcome, Unshielded, VelocityFilter,
};
pub use error::{Result, SimError};
pub use multi::{MultiEnv, MultiError, MultiSource};
pub use scenario::families::{
    FAMILIES, Family, FamilyParams, MULTI_FAMILIES, TargetBehaviour, generate, generate_by_name,
    generate_multi, is_multi_family,
};
pub use scenario::source::{ScenarioSource, is_family, next_episode_seed};
pub use scenario::{
    AvoidanceCone, Behaviour, Bounds, FileFormat, NonCompliance, OwnShipSpec, Scenario,
    ScenarioError, ShipSpec, StaticObstacle, TargetSpec, load_scenario_file, save_scenario_file,
};
pub use sea::disturbance::{
    CurrentConfig, CurrentVariation, Disturbance, DisturbanceConfig, WindConfig,
};
pub use sea::obstacles::{ObstacleConfig, ObstacleDisc, Obstacles};
pub use sea::spatial::HashGrid;
pub use shield::{
    ContactDisc, Inflation, ManoeuvreConfig, OwnKinematics, Rule17Config, SHIELD_MODES, Shield,
    ShieldConfig, ShieldMode, ShieldReport, StaticDisc,
};
pub use traffic::{BehaviourKind, TrafficConfig};
pub use vessel::dynamics::{Controls, advance, execute, integrate};
pub use vessel::reach::{Plan, ReachableSet, vcs};
pub use vessel::sensor::{Contact, Kinematics, Sensor, SensorConfig};
pub use vessel::track::{ContactTrack, TrackConfig, TrackCovariance, Tracker};
pub use vessel::{Command, VesselPreset, VesselState};
pub use world::{
    Collision, NearMiss, OtherBody, PairReport, Ship, ShipRole, StepEvents, TrafficCollision,
    World, WorldConfig,
};
