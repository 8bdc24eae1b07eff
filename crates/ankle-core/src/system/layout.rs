//! Where each block of the state vector starts, and the states' names.

use crate::model::Model;

/// Where each block of the state vector starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    pub n_ligaments: usize,
    pub n_muscles: usize,
}

impl StateLayout {
    pub fn of(model: &Model) -> Self {
        Self {
            n_ligaments: model.n_ligaments(),
            n_muscles: model.n_muscles(),
        }
    }
    pub const Q: usize = 0;
    pub const QDOT: usize = 2;
    pub fn ligament(&self, i: usize) -> usize {
        4 + i
    }
    pub fn fiber(&self, m: usize) -> usize {
        4 + self.n_ligaments + m
    }
    pub fn activation(&self, m: usize) -> usize {
        4 + self.n_ligaments + self.n_muscles + m
    }
    pub fn dim(&self) -> usize {
        4 + self.n_ligaments + 2 * self.n_muscles
    }
    /// Names of the state components, in order.
    pub fn names(&self, model: &Model) -> Vec<String> {
        let mut v = vec!["qa".into(), "qs".into(), "qa_dot".into(), "qs_dot".into()];
        v.extend(
            model
                .ligaments
                .iter()
                .map(|l| format!("{}.branch_stretch", l.name)),
        );
        v.extend(
            model
                .muscles
                .iter()
                .map(|m| format!("{}.fiber_length", m.name)),
        );
        v.extend(
            model
                .muscles
                .iter()
                .map(|m| format!("{}.activation", m.name)),
        );
        v
    }
}
