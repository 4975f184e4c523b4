//! # omniform
//!
//! Optimal wheel headings, control and simulation for modular omnidirectional robot structures
//! built from single-wheeled modules (Wang, Su et al., "Aggregating Single-wheeled Mobile Robots for
//! Omnidirectional Movements", BIGAI).
//!
//! Data flows one way: [`formation`] (file model, validation) → [`kinematics`] (the matrix M) →
//! [`objective`] (f(θ) = cond(M) + σ_max(M)², rank rule, lower bound) → [`optimize`] (multi-start
//! Nelder-Mead and particle swarm, structured polish) → [`report`] (result files, checks) →
//! [`plot`]; [`trajectory`] (reference paths) → [`control`] (controllers only: the structure's PI
//! law, the module's Kanayama law) → [`sim`] (one fixed-step engine over plants — kinematic,
//! unicycle, and the dynamic model of [`physics`] on rapier2d — with the energy account, the energy
//! check and the configuration comparison); [`sweep`] runs many formations; [`aggregate`] gathers
//! lone modules around an object, docks them, turns their wheels and carries the object, as a
//! pipeline of stages; [`reproduce`] reruns the paper's study. [`params`] is the one home of the
//! paper's Table I and the simulation defaults.
//! [`linalg`] holds the small dense linear algebra the numerical code shares, [`math`] the one
//! implementation of the elementary functions (the same bits on every target, the browser's too)
//! and [`spec`] the one parser of `name:key=value` command-line specs. SI units throughout: metres, radians, seconds.
//! [`command`] holds one request type and one run function per subcommand (what the command line
//! and the Python package call) and [`io`] the all-or-nothing output sets they write through.
//! [`export`] writes a structure as MJCF (MuJoCo) or URDF (ROS 2, Gazebo, Isaac Sim, PyBullet).
//! The design notes are in docs/design.md.

pub mod aggregate;
pub mod clock;
pub mod command;
pub mod control;
pub mod export;
pub mod formation;
pub mod io;
pub mod kinematics;
pub mod linalg;
pub mod math;
pub mod objective;
pub mod optimize;
pub mod params;
pub mod physics;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod sim;
pub mod spec;
pub mod sweep;
pub mod trajectory;

pub use formation::{Formation, FormationError};
pub use objective::{Evaluation, Objective};
