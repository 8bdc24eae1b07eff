//! Rehabilitation: limits per ligament and for the robot ([`limits`]), assessing a candidate
//! trajectory against them ([`assess`]) and planning the largest safe range ([`plan`]).

pub mod assess;
pub mod limits;
pub mod plan;

pub use assess::{assess, assess_table, Assessment, Candidate, Interval, LigamentAssessment};
pub use limits::{parse_injuries, LigamentLimit, Limits, DEFAULT_SAFETY_FACTOR};
pub use plan::{plan, rosette, Direction, DirectionPlan, Plan, PlanOptions};
