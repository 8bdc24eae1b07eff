//! # ankle-core
//!
//! A musculoskeletal model of the human ankle complex after Jamwal et al. (2017):
//! ankle and subtalar revolute joints in series, ligaments with a Maxwell branch,
//! Hill-type muscle-tendon units. The modules follow one evaluation of the
//! right-hand side from top to bottom:
//!
//! [`spec`] (model file) → [`model`] (validated, compiled) → [`kinematics`] → [`path`]
//! (element lengths, moment arms) → [`force`] (ligament and muscle laws) →
//! [`dynamics`] (mass matrix, bias, gravity) → [`system`] (the ODE right-hand side) →
//! [`integrate`] (DOPRI5, Radau IIA) → [`simulate`] (forward and prescribed-motion runs).

pub mod batch;
pub mod build;
pub mod cancel;
pub mod cpu;
pub mod dynamics;
pub mod error;
pub mod experiments;
pub mod fit;
pub mod force;
pub mod inputs;
pub mod integrate;
pub mod kinematics;
pub mod memory;
pub mod mesh;
pub mod model;
pub mod osim;
pub mod output;
pub mod path;
pub mod rehab;
pub mod scene;
pub mod simd;
pub mod simulate;
pub mod spec;
pub mod stages;
pub mod system;
pub mod table;
pub mod text;
pub mod trig;
pub mod variants;

pub use error::{AnkleError, IntegrationFailure, Result};
pub use model::Model;
