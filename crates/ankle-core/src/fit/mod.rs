//! Identifying a subject's parameters from measurements by nonlinear least squares
//! ([`lm`]): the joint axes from foot poses ([`kinematics`]).

pub mod kinematics;
pub mod lm;

pub use kinematics::{fit_kinematics, FittedAxis, KinematicFit, PoseData};
pub use lm::{levenberg_marquardt, LeastSquares};
